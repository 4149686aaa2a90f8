"""pushjax's SAC learner: one compiled program that steps the environments, fills the replay
buffer and runs the gradient updates, used for prefill, training and evaluation alike.

Brax supplies the pieces (the SAC networks and their tanh-Gaussian distribution, the running
observation normalizer, the environment wrappers); the loop is ours:

``chunk(state, env_state, buffer, stats, evaluating)`` runs ``steps_per_call`` vectorized
environment steps. Each step:

1. acts: the actor's sample (training) or its mode (``evaluating``); in training, the first
   ``demo_fraction`` of each device's environments may act with the scripted pusher instead
   (``SACConfig.demo_fraction``: scripted exploration);
2. steps every environment once (``pushjax.wrappers``: a fresh randomized episode replaces
   one that ended);
3. training only: inserts the transitions, updates the observation normalizer, and, once the
   buffer holds ``min_replay_size`` transitions, runs ``grad_updates_per_step`` SAC updates
   (entropy coefficient, clipped double-Q critics, actor (none in the first
   ``actor_delay_steps`` env steps; with ``bc_weight``, pulled toward the --init-from source's
   actions), Polyak target);
4. adds each finished episode's sums to ``stats`` (evaluation: the first episode of each
   environment only).

So the physics is traced and compiled once (the reset, which is kinematics only, is a second,
small program). Prefill is training whose updates have not started yet; evaluation is a
fresh batch of ``num_envs`` episodes run ``ceil(max_steps / steps_per_call)`` calls long.

Differences from Brax's ``sac.train`` (``--algo brax``), on purpose:

* time-limit truncation is bootstrapped (the episode's true last observation is kept by the
  wrapper); Brax drops truncated transitions from the critic loss;
* a fixed entropy coefficient is a plain setting (``SACConfig.alpha``), no patched loss;
* the whole learner state is a flax struct, saved with ``flax.serialization`` (msgpack).

Several devices: the program is mapped over the devices (``device_mapped``: ``shard_map`` over
the local devices; several processes: ``jax.pmap``); each device steps ``num_envs / devices``
environments into its own buffer and samples ``batch_size / devices`` transitions; gradients
and normalizer statistics are averaged across devices, so the parameters stay identical.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, NamedTuple

import flax.struct
import jax
import jax.numpy as jnp
import optax
from brax.training.acme import running_statistics, specs
from brax.training.agents.sac import networks as sac_networks

from pushjax.config import ConfigError, SACConfig, TrainConfig
from pushjax.training import checkpoint as ckpt
from pushjax.training import replay
from pushjax.training.networks import make_networks

AXIS = "devices"  # the device axis of the collectives (shard_map / pmap)


class LearnerState(flax.struct.PyTreeNode):
    """Everything that training changes (identical on every device)."""

    policy_params: Any
    q_params: Any
    target_q_params: Any
    log_alpha: jax.Array
    policy_opt: Any
    q_opt: Any
    alpha_opt: Any
    normalizer: running_statistics.RunningStatisticsState
    env_steps: jax.Array      # int32: environment steps trained on (all devices)
    grad_steps: jax.Array     # int32: gradient updates
    key: jax.Array
    # (normalizer, policy params) of the --init-from source, frozen: the behaviour-cloning
    # anchor (SACConfig.bc_weight > 0), else None (and absent from older learner states)
    anchor: Any = None


class EpisodeStats(NamedTuple):
    """Per-environment sums over finished episodes (``sums[k]``: episode sums of metric k)."""

    count: jax.Array             # (n,) episodes finished
    sums: dict                   # metric -> (n,)
    loss: jax.Array              # (3,) summed critic loss, actor loss, alpha over updates
    updates: jax.Array           # () updates summed in ``loss``


@dataclass(frozen=True)
class Layout:
    """How a run is spread over devices and calls (all counts per device unless named)."""

    devices: int
    envs_per_device: int
    batch_per_device: int
    capacity_per_device: int
    min_replay_per_device: int
    steps_per_call: int          # vectorized steps per call of the program
    calls_per_epoch: int
    eval_calls: int              # calls per evaluation batch
    eval_batches: int            # batches of num_envs episodes per evaluation

    @property
    def env_steps_per_epoch(self) -> int:
        return self.devices * self.envs_per_device * self.steps_per_call * self.calls_per_epoch


def layout(cfg: TrainConfig, devices: int, total_steps: int | None = None, epochs: int | None = None) -> Layout:
    """Split ``cfg`` over ``devices``; raises ConfigError naming the options that do not fit.
    ``total_steps`` / ``epochs``: what is left to train (resume), default the configuration's."""
    sac = cfg.sac
    total_steps = cfg.total_steps if total_steps is None else total_steps
    epochs = cfg.epochs if epochs is None else epochs
    if cfg.num_envs % devices:
        raise ConfigError(f"--num-envs ({cfg.num_envs}) must be a multiple of the device count ({devices})")
    if sac.batch_size % devices:
        raise ConfigError(f"--batch-size ({sac.batch_size}) must be a multiple of the device count ({devices})")
    n = cfg.num_envs // devices
    capacity = replay.ring_capacity(sac.replay_buffer_size // devices, n)
    if sac.batch_size > sac.replay_buffer_size:
        raise ConfigError(f"--batch-size ({sac.batch_size}) is larger than --buffer-size ({sac.replay_buffer_size})")
    if sac.min_replay_size > sac.replay_buffer_size:
        raise ConfigError(f"--min-replay ({sac.min_replay_size}) is larger than --buffer-size "
                          f"({sac.replay_buffer_size}): training would never start")
    # n-step targets need n - 1 newer rows of every environment: prefill at least n steps
    min_replay = max(1, math.ceil(sac.min_replay_size / devices), sac.n_step * n)
    if min_replay > capacity:
        raise ConfigError(
            f"learning would never start: the replay buffer holds {capacity * devices:,} transitions (--buffer-size "
            f"{sac.replay_buffer_size:,} in whole steps of {cfg.num_envs} envs) and updates wait for "
            f"{min_replay * devices:,} (--min-replay {sac.min_replay_size:,}, at least --n-step x --num-envs); "
            "raise --buffer-size or lower --min-replay / --n-step")
    iters = max(1, math.ceil(total_steps / epochs / cfg.num_envs))  # vectorized steps per epoch
    per_call = max(1, min(cfg.steps_per_call, iters))
    max_steps = cfg.env.task.max_steps
    return Layout(devices=devices, envs_per_device=n, batch_per_device=sac.batch_size // devices,
                  capacity_per_device=capacity,
                  min_replay_per_device=min_replay,
                  steps_per_call=per_call, calls_per_epoch=math.ceil(iters / per_call),
                  eval_calls=math.ceil(max_steps / per_call),
                  eval_batches=max(1, math.ceil(cfg.eval_episodes / cfg.num_envs)))


def _optimizer(sac: SACConfig) -> optax.GradientTransformation:
    if sac.weight_decay:
        return optax.adamw(sac.learning_rate, weight_decay=sac.weight_decay)
    return optax.adam(sac.learning_rate)


def target_entropy(sac: SACConfig, action_size: int) -> float:
    """The learned alpha's entropy target; default -0.5 * action_size (Brax's choice)."""
    return -0.5 * action_size if sac.target_entropy is None else float(sac.target_entropy)


class Learner:
    """The SAC learner for one configuration and environment (see the module docstring).

    ``env``: a batched, auto-resetting Brax env (``pushjax.wrappers.wrap_for_training``)
    whose ``info`` holds ``final_obs`` and ``truncation``."""

    def __init__(self, cfg: TrainConfig, env, obs_size: int, action_size: int, plan: Layout):
        self.cfg, self.env, self.plan = cfg, env, plan
        self.sac = cfg.sac
        self.obs_size, self.action_size = obs_size, action_size
        self.nets: sac_networks.SACNetworks = make_networks(cfg.sac, obs_size, action_size)
        self.dist = self.nets.parametric_action_distribution
        self.opt = _optimizer(cfg.sac)
        self.target_entropy = target_entropy(cfg.sac, action_size)
        self.learn_alpha = cfg.sac.alpha is None
        self.axis = AXIS  # the program is always device-mapped (one device: the collectives are no-ops)
        self.metric_keys: tuple[str, ...] = ()  # set by init_stats from the env's episode metrics
        # environments per device that act with the scripted pusher in training (demo_fraction)
        # (at least one when the fraction is above 0, so a small run does not silently have none)
        self.demo_envs = max(int(round(cfg.sac.demo_fraction * plan.envs_per_device)), int(cfg.sac.demo_fraction > 0))

    # -- state ----------------------------------------------------------------------------
    def init(self, key: jax.Array) -> LearnerState:
        """A fresh learner state (unreplicated)."""
        k_pol, k_q, key = jax.random.split(key, 3)
        policy_params = self.nets.policy_network.init(k_pol)
        q_params = self.nets.q_network.init(k_q)
        alpha0 = self.sac.alpha_init if self.learn_alpha else self.sac.alpha
        log_alpha = jnp.asarray(math.log(max(alpha0, 1e-30)), jnp.float32)
        norm = running_statistics.init_state(specs.Array((self.obs_size,), jnp.float32))
        return LearnerState(policy_params=policy_params, q_params=q_params, target_q_params=q_params,
                            log_alpha=log_alpha, policy_opt=self.opt.init(policy_params),
                            q_opt=self.opt.init(q_params), alpha_opt=self.opt.init(log_alpha),
                            normalizer=norm, env_steps=jnp.zeros((), jnp.int32),
                            grad_steps=jnp.zeros((), jnp.int32), key=key,
                            # bc_weight: a placeholder of the anchor's shapes (the template of a
                            # resume); pushjax_sac sets the source's after the warm start
                            anchor=(norm, policy_params) if self.sac.bc_weight else None)

    def init_buffer(self) -> replay.ReplayBuffer:
        return replay.init(self.plan.capacity_per_device, self.obs_size, self.action_size)

    def init_stats(self, env_state) -> EpisodeStats:
        """Zero stats for a batch ``env_state`` (one device's)."""
        ep = env_state.info["episode_metrics"]
        self.metric_keys = tuple(sorted(ep))
        n = env_state.done.shape[0]
        return EpisodeStats(jnp.zeros((n,)), {k: jnp.zeros((n,)) for k in self.metric_keys},
                            jnp.zeros((3,)), jnp.zeros(()))

    # -- losses (Brax's SAC losses, with the discount carrying termination only) ------------
    def _alpha_loss(self, log_alpha, policy_params, norm, obs, key):
        dp = self.nets.policy_network.apply(norm, policy_params, obs)
        logp = self.dist.log_prob(dp, self.dist.sample_no_postprocessing(dp, key))
        return jnp.mean(jnp.exp(log_alpha) * jax.lax.stop_gradient(-logp - self.target_entropy))

    def _critic_loss(self, q_params, policy_params, norm, target_q_params, alpha, tr: replay.Transition, key):
        q = self.nets.q_network.apply(norm, q_params, tr.obs, tr.action)
        dp = self.nets.policy_network.apply(norm, policy_params, tr.next_obs)
        raw = self.dist.sample_no_postprocessing(dp, key)
        logp = self.dist.log_prob(dp, raw)
        next_q = self.nets.q_network.apply(norm, target_q_params, tr.next_obs, self.dist.postprocess(raw))
        next_v = jnp.min(next_q, axis=-1) - alpha * logp
        target = jax.lax.stop_gradient(tr.reward * self.sac.reward_scaling + tr.discount * self.sac.discount * next_v)
        return 0.5 * jnp.mean(jnp.square(q - target[:, None]))

    def _actor_loss(self, policy_params, norm, q_params, alpha, obs, key, anchor):
        dp = self.nets.policy_network.apply(norm, policy_params, obs)
        raw = self.dist.sample_no_postprocessing(dp, key)
        logp = self.dist.log_prob(dp, raw)
        q = self.nets.q_network.apply(norm, q_params, obs, self.dist.postprocess(raw))
        loss = jnp.mean(alpha * logp - jnp.min(q, axis=-1))
        if self.sac.bc_weight:  # the behaviour-cloning anchor: stay near the source's actions
            ref = jax.lax.stop_gradient(self.dist.mode(self.nets.policy_network.apply(*anchor, obs)))
            gap = jnp.sum(jnp.square(self.dist.mode(dp) - ref), axis=-1)
            loss = loss + self.sac.bc_weight * jnp.mean(gap)
        return loss

    def _step(self, loss_fn, params, opt_state, *args):
        loss, grads = jax.value_and_grad(loss_fn)(params, *args)
        grads = jax.lax.pmean(grads, self.axis)
        loss = jax.lax.pmean(loss, self.axis)
        updates, opt_state = self.opt.update(grads, opt_state, params)
        return optax.apply_updates(params, updates), opt_state, loss

    def update(self, s: LearnerState, tr: replay.Transition, key) -> tuple[LearnerState, jax.Array]:
        """One SAC gradient update on the minibatch ``tr``: (new state, [critic, actor, alpha])."""
        k_alpha, k_critic, k_actor = jax.random.split(key, 3)
        log_alpha, alpha_opt = s.log_alpha, s.alpha_opt
        if self.learn_alpha:
            log_alpha, alpha_opt, _ = self._step(self._alpha_loss, log_alpha, alpha_opt, s.policy_params,
                                                 s.normalizer, tr.obs, k_alpha)
        alpha = jnp.exp(log_alpha)
        q_params, q_opt, critic_loss = self._step(self._critic_loss, s.q_params, s.q_opt, s.policy_params,
                                                  s.normalizer, s.target_q_params, alpha, tr, k_critic)
        policy_params, policy_opt, actor_loss = self._step(self._actor_loss, s.policy_params, s.policy_opt,
                                                           s.normalizer, q_params, alpha, tr.obs, k_actor, s.anchor)
        if self.sac.actor_delay_steps:  # critics only, for the first actor_delay_steps env steps;
            # a learned alpha waits too (against a frozen actor its gradient keeps one sign)
            act = s.env_steps >= self.sac.actor_delay_steps
            policy_params, policy_opt, log_alpha, alpha_opt = jax.tree.map(
                lambda new, old: jnp.where(act, new, old), (policy_params, policy_opt, log_alpha, alpha_opt),
                (s.policy_params, s.policy_opt, s.log_alpha, s.alpha_opt))
        tau = self.sac.tau
        target = jax.tree.map(lambda t, q: (1 - tau) * t + tau * q, s.target_q_params, q_params)
        s = s.replace(policy_params=policy_params, q_params=q_params, target_q_params=target,
                      log_alpha=log_alpha, policy_opt=policy_opt, q_opt=q_opt, alpha_opt=alpha_opt,
                      grad_steps=s.grad_steps + 1)
        return s, jnp.stack([critic_loss, actor_loss, alpha])

    def _sample(self, buf: replay.ReplayBuffer, key) -> replay.Transition:
        """A minibatch of this device's buffer: one-step transitions, or n-step ones (``n_step``)."""
        if self.sac.n_step == 1:
            return replay.sample(buf, key, self.plan.batch_per_device)
        return replay.sample_n_step(buf, key, self.plan.batch_per_device, self.sac.n_step,
                                    self.plan.envs_per_device, self.sac.discount)

    def _updates(self, s: LearnerState, buf: replay.ReplayBuffer, key) -> tuple[LearnerState, jax.Array]:
        """``grad_updates_per_step`` updates, each on a fresh minibatch of this device's buffer."""
        def body(s, k):
            k_sample, k_update = jax.random.split(k)
            return self.update(s, self._sample(buf, k_sample), k_update)
        s, losses = jax.lax.scan(body, s, jax.random.split(key, self.sac.grad_updates_per_step))
        return s, jnp.sum(losses, axis=0)

    # -- the program ------------------------------------------------------------------------
    def _local_key(self, key):
        """This device's key: the state's key is identical on every device."""
        return jax.random.fold_in(key, jax.lax.axis_index(self.axis))

    def _demo_actions(self, s: LearnerState, obs, action, training, key):
        """``action`` with the scripted pusher's (plus noise) in this device's first
        ``demo_envs`` environments, while training and within ``demo_steps`` env steps."""
        from pushjax.scripted import scripted_action  # noqa: PLC0415
        from pushjax.task import observation_names  # noqa: PLC0415

        task = self.cfg.env.task
        if task.randomize_target:
            i = observation_names(task).index("tx")
            targets = obs[:, i:i + 2]
        else:
            targets = jnp.broadcast_to(jnp.asarray(task.target_xy_m, obs.dtype), (obs.shape[0], 2))
        demo = jax.vmap(lambda o, t: scripted_action(o, t, task, jnp))(obs, targets)
        noise = self.sac.demo_noise * jax.random.normal(jax.random.fold_in(self._local_key(key), 1), demo.shape)
        demo = jnp.clip(demo + noise, -1.0, 1.0).astype(action.dtype)
        active = training & ((self.sac.demo_steps == 0) | (s.env_steps < self.sac.demo_steps))
        use = active & (jnp.arange(obs.shape[0]) < self.demo_envs)
        return jnp.where(use[:, None], demo, action)

    def chunk(self, s: LearnerState, env_state, buf: replay.ReplayBuffer, stats: EpisodeStats, evaluating):
        """``steps_per_call`` vectorized steps (see the module docstring). ``evaluating``: a
        bool scalar. Returns (state, env_state, buffer, stats)."""
        evaluating = jnp.asarray(evaluating, bool)
        training = ~evaluating
        n_total = self.plan.devices * self.plan.envs_per_device

        def one_step(carry, _):
            s, es, buf, st = carry
            key, k_act, k_upd = jax.random.split(s.key, 3)
            s = s.replace(key=key)
            dp = self.nets.policy_network.apply(s.normalizer, s.policy_params, es.obs)
            sampled = self.dist.sample(dp, self._local_key(k_act))
            action = jnp.where(evaluating, self.dist.mode(dp), sampled)
            if self.demo_envs:
                action = self._demo_actions(s, es.obs, action, training, k_act)
            ns = self.env.step(es, action)
            done = ns.done
            termination = done * (1 - ns.info["truncation"])
            tr = replay.Transition(es.obs, action, ns.reward, 1.0 - termination, ns.info["final_obs"], done)
            buf = jax.lax.cond(training, lambda b: replay.insert(b, tr), lambda b: b, buf)
            norm = running_statistics.update(s.normalizer, es.obs, pmap_axis_name=self.axis)
            s = s.replace(normalizer=jax.tree.map(lambda new, old: jnp.where(training, new, old), norm, s.normalizer),
                          env_steps=s.env_steps + jnp.where(training, n_total, 0).astype(jnp.int32))
            ready = training & (buf.size >= self.plan.min_replay_per_device)
            s, loss = jax.lax.cond(ready, lambda s: self._updates(s, buf, self._local_key(k_upd)),
                                   lambda s: (s, jnp.zeros((3,))), s)
            counted = done * jnp.where(evaluating, st.count == 0, True)
            ep = ns.info["episode_metrics"]
            st = EpisodeStats(st.count + counted, {k: st.sums[k] + counted * ep[k] for k in self.metric_keys},
                              st.loss + loss, st.updates + jnp.where(ready, self.sac.grad_updates_per_step, 0))
            return (s, ns, buf, st), None

        (s, env_state, buf, stats), _ = jax.lax.scan(one_step, (s, env_state, buf, stats), None,
                                                     length=self.plan.steps_per_call)
        return s, env_state, buf, stats


def restore_state(template: LearnerState, raw: dict) -> LearnerState:
    """A saved learner state dict restored into ``template`` (``checkpoint.restore``); a state
    saved before ``LearnerState.anchor`` existed restores into a run without the anchor."""
    if template.anchor is None and "anchor" not in raw:
        raw = {**raw, "anchor": None}
    return ckpt.restore(template, raw, "learner state")


def summarize(stats: EpisodeStats) -> dict:
    """Brax-style figures from (device-stacked) stats: ``eval/episode_<metric>`` (mean over
    finished episodes of the per-episode sum), ``eval/avg_episode_length``, episode count,
    mean critic / actor loss and alpha over the updates."""
    import numpy as np  # noqa: PLC0415

    count = float(np.sum(stats.count))
    out = {"episodes": count}
    for k, v in stats.sums.items():
        mean = float(np.sum(v)) / count if count else float("nan")
        if k == "sum_reward":
            out["eval/episode_reward"] = mean
        elif k == "length":
            out["eval/avg_episode_length"] = mean
        else:
            out[f"eval/episode_{k}"] = mean
    updates = float(np.mean(stats.updates))  # identical on every device
    loss = np.asarray(stats.loss).reshape(-1, 3).mean(axis=0) / max(updates, 1)
    if updates:
        out.update({"training/critic_loss": float(loss[0]), "training/actor_loss": float(loss[1]),
                    "training/alpha": float(loss[2])})
    out["updates"] = updates
    return out


def replicate(tree, devices: int):
    return jax.tree.map(lambda x: jnp.broadcast_to(x, (devices,) + jnp.shape(x)), tree)


def unreplicate(tree):
    return jax.tree.map(lambda x: x[0], tree)


def policy_params(s: LearnerState) -> tuple:
    """(normalizer, policy parameters): what ``pushjax.policy`` needs to act."""
    return s.normalizer, s.policy_params


def device_mapped(fn: Callable, devices: int) -> Callable:
    """``fn`` (one device's arrays) over device-stacked arrays (leading axis ``devices``), as a
    ``shard_map`` over the first ``devices`` local devices with ``fn``'s collectives on ``AXIS``.
    Unlike ``pmap`` this is a plain function that ``jax.jit`` and ``jax.export`` take
    (``pushjax.training.program_cache``); with one device it is what ``pmap`` lowers to. Its
    ``sharding`` attribute is every argument leaf's sharding (the mesh split on ``AXIS``)."""
    import numpy as np  # noqa: PLC0415
    from jax.sharding import Mesh, PartitionSpec  # noqa: PLC0415

    mesh = Mesh(np.array(jax.local_devices()[:devices]), (AXIS,))

    def one(x):
        if x.shape[0] != 1:  # pmap would refuse a leading axis other than the device count too
            raise ValueError(f"device-mapped arguments need a leading axis of {devices} (one per device)")
        return x[0]

    def per_device(*args):
        out = fn(*jax.tree.map(one, args))
        return jax.tree.map(lambda x: x[None], out)

    mapped = jax.shard_map(per_device, mesh=mesh, in_specs=PartitionSpec(AXIS), out_specs=PartitionSpec(AXIS),
                           check_vma=False)
    mapped.sharding = jax.sharding.NamedSharding(mesh, PartitionSpec(AXIS))  # of every argument leaf
    return mapped


def make_programs(learner: Learner) -> tuple[Callable, Callable]:
    """(reset, chunk) over device-stacked arrays. ``reset(keys)`` takes (devices,
    envs_per_device, 2) keys. One process: both are ``device_mapped`` and not yet jitted
    (``pushjax.training.program_cache`` jits or loads them; the chunk with its env state, buffer
    and stats donated: ``CHUNK_DONATED``). Several processes (``jax.distributed``): both are
    ``jax.pmap``-ed, whose axis spans every process's devices."""
    devices = learner.plan.devices
    if jax.process_count() > 1:
        return (jax.pmap(learner.env.reset, axis_name=AXIS),
                jax.pmap(learner.chunk, axis_name=AXIS, donate_argnums=CHUNK_DONATED))
    return device_mapped(learner.env.reset, devices), device_mapped(learner.chunk, devices)


CHUNK_DONATED = (1, 2, 3)  # chunk(state, env_state, buffer, stats, evaluating): env state, buffer, stats
