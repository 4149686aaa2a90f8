"""``--algo pushjax``: epochs of the learner's compiled program, evaluations, checkpoints.

Per epoch: ``calls_per_epoch`` calls of the program in training mode, then an evaluation
(``eval_batches`` fresh batches of ``num_envs`` randomized episodes, the actor's mode, the
first episode of each environment counted; so at least ``eval_episodes`` episodes). An
evaluation before training comes first, as with Brax.

Compile time: the reset and the program are compiled ahead of time (``lower().compile()``)
and the seconds each took are logged in every epoch record (``compile_s``), so a cold and
a warm start can be told apart (with the persistent compile cache the second is a load).
"""
from __future__ import annotations

import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from pushjax.config import TrainConfig
from pushjax.mjx_env import PushEnv
from pushjax.training import checkpoint as ckpt
from pushjax.training import learner as lrn
from pushjax.training import replay, warm_start
from pushjax.training.logs import StartupClock
from pushjax.wrappers import wrap_for_training


def _bar(total: int, desc: str, enabled: bool):
    """A tqdm progress bar (ETA within the epoch) on stderr, or None (quiet, or no tqdm)."""
    if not enabled:
        return None
    try:
        from tqdm import tqdm  # noqa: PLC0415
    except ImportError:
        return None
    return tqdm(total=total, desc=desc, unit="step", unit_scale=True, leave=False, file=sys.stderr,
                dynamic_ncols=True, mininterval=0.5)


class Program:
    """The compiled reset and chunk programs of one learner, with their compile seconds.

    Both go through ``pushjax.training.program_cache`` (a warm start loads the traced programs
    instead of tracing the physics again) on MJX-JAX in one process with the compile cache on;
    ``reset_source`` / ``chunk_source`` say whether they came from there."""

    def __init__(self, learner: lrn.Learner, state, env_keys, buffer):
        from pushjax.compile_cache import active_dir  # noqa: PLC0415
        from pushjax.training import program_cache  # noqa: PLC0415

        reset, chunk = lrn.make_programs(learner)
        several_processes = jax.process_count() > 1  # pmap: neither exportable nor cached
        cache_dir = None if several_processes else active_dir()
        if getattr(learner.env, "impl", "jax") != "jax" or not program_cache.enabled(cache_dir):
            cache_dir = None  # MJX-Warp registers its kernels while tracing: trace every run
        parts = program_parts(learner) if cache_dir else ()
        sharding = chunk.sharding if learner.plan.devices > 1 and not several_processes else None

        def build(fn, args, name, **kw) -> tuple:
            """(call, compile seconds, source) of ``fn`` compiled for ``args``."""
            if several_processes:
                t = time.perf_counter()
                return fn.lower(*args).compile(), time.perf_counter() - t, "traced"
            got = program_cache.compile_program(fn, args, name=name, parts=parts, cache_dir=cache_dir,
                                                in_sharding=sharding, **kw)
            return got.call, got.seconds, got.source

        self.reset, self.compile_reset_s, self.reset_source = build(reset, (env_keys,), "reset")
        env_state = self.reset(env_keys)
        self.train_flag = jnp.zeros((learner.plan.devices,), bool)
        self.eval_flag = jnp.ones((learner.plan.devices,), bool)
        args = (state, env_state, buffer, self.zero_stats(learner, env_state), self.train_flag)
        self.chunk, self.compile_chunk_s, self.chunk_source = build(
            chunk, args, "chunk", out_like=args[:4], donate_argnums=lrn.CHUNK_DONATED)
        self.learner = learner
        self.first_env_state = env_state

    @staticmethod
    def zero_stats(learner: lrn.Learner, env_state) -> lrn.EpisodeStats:
        """Zero episode statistics (devices, ...) for ``env_state``: ``learner.init_stats``'s
        shapes, built on the host (no eager device ops: each costs a compile at startup)."""
        one = jax.eval_shape(learner.init_stats, jax.tree.map(
            lambda x: jax.ShapeDtypeStruct(x.shape[1:], x.dtype), env_state))
        d = learner.plan.devices
        return jax.tree.map(lambda x: jnp.asarray(np.zeros((d,) + x.shape, x.dtype)), one)

    @property
    def compile_s(self) -> dict:
        """Seconds per program (with the program cache a hit's chunk time is a load and compile)."""
        return {"reset": round(self.compile_reset_s, 2), "chunk": round(self.compile_chunk_s, 2)}


def program_parts(learner: lrn.Learner) -> tuple[str, ...]:
    """What decides the chunk program besides the source and the arguments' shapes: the env and
    SAC settings, the layout fields the program reads (not the seed or the run length) and the
    environment's digest of what its step closes over (``PushEnv.program_digest``: the scene)."""
    import json  # noqa: PLC0415

    from pushjax.config import to_dict  # noqa: PLC0415

    p = learner.plan
    return (json.dumps(to_dict(learner.cfg.env), sort_keys=True, default=str),
            json.dumps(to_dict(learner.cfg.sac), sort_keys=True, default=str),
            f"{p.devices},{p.envs_per_device},{p.batch_per_device},{p.min_replay_per_device},{p.steps_per_call}",
            type(learner.env).__name__,
            learner.env.program_digest() if hasattr(learner.env, "program_digest") else "")


def _env_keys(key, plan: lrn.Layout):
    return jax.random.split(key, plan.devices * plan.envs_per_device).reshape(plan.devices, plan.envs_per_device, -1)


def build_learner(cfg: TrainConfig, devices: int, steps: int | None = None, epochs: int | None = None) -> lrn.Learner:
    """The learner of ``cfg`` over ``devices`` on a freshly built PushEnv (not compiled yet)."""
    plan = lrn.layout(cfg, devices, steps, epochs)
    env = PushEnv(cfg.env, max_worlds=plan.envs_per_device)
    return lrn.Learner(cfg, wrap_for_training(env, cfg.env.task.max_steps), env.observation_size,
                       env.action_size, plan)


def run(cfg: TrainConfig, devices: int, steps: int, epochs: int, resume, sink, *, progress: bool = True,
        started_at: float | None = None) -> tuple:
    """Train ``steps`` env steps in ``epochs`` epochs, reporting to ``sink``; returns the final
    (normalizer, policy) parameters. ``started_at`` (``time.time()``) is the origin of the
    startup breakdown (``StartupClock``)."""
    clock = StartupClock(started_at)
    learner = build_learner(cfg, devices, steps, epochs)
    plan = learner.plan
    key = jax.random.PRNGKey(cfg.seed)
    k_init, k_env, k_eval = jax.random.split(key, 3)
    # Several hosts (jax.distributed): identical learner state everywhere, own episodes per host.
    k_env, k_eval = (jax.random.fold_in(k, jax.process_index()) for k in (k_env, k_eval))
    state = jax.jit(learner.init)(k_init)  # one program, not a few hundred eager ops
    buffer_r = lrn.replicate(learner.init_buffer(), devices)
    if resume is not None:
        state = lrn.restore_state(state, resume.learner_state)
        if resume.replay_buffer is not None:  # saved by a run on the same number of devices
            buffer_r = replay.restore_state(jax.device_get(buffer_r), resume.replay_buffer, plan.envs_per_device,
                                            ckpt.restore)
        k_env = jax.random.fold_in(k_env, int(state.env_steps))  # fresh episodes, not a replay
    elif cfg.init_from is not None:  # fine-tuning: a new run with the networks of another
        state = warm_start.apply(jax.device_get(state), cfg.init_from, learner.learn_alpha)
        if cfg.sac.bc_weight:  # the behaviour-cloning anchor: the source's policy, frozen
            state = state.replace(anchor=(state.normalizer, state.policy_params))
    state_r = lrn.replicate(jax.tree.map(jnp.asarray, state), devices)
    buffer_r = jax.tree.map(jnp.asarray, buffer_r)
    jax.block_until_ready(buffer_r)
    clock.lap("environment")

    program = Program(learner, state_r, _env_keys(k_env, plan), buffer_r)
    jax.block_until_ready(program.first_env_state)
    clock.lap("compile")
    env_state = program.first_env_state
    compile_s = program.compile_s
    print(f"compiled in {sum(compile_s.values()):.1f} s (reset {compile_s['reset']:.1f} s, {program.reset_source}, "
          f"training/evaluation program {compile_s['chunk']:.1f} s, {program.chunk_source}); {plan.devices} device(s) x "
          f"{plan.envs_per_device} envs, {plan.calls_per_epoch} calls x {plan.steps_per_call} steps per epoch",
          file=sys.stderr, flush=True)

    def evaluate(state_r, buffer_r, epoch):
        total = None
        for b in range(plan.eval_batches):
            es = program.reset(_env_keys(jax.random.fold_in(k_eval, epoch * 1000 + b), plan))
            st = program.zero_stats(learner, es)
            for _ in range(plan.eval_calls):
                state_r, es, buffer_r, st = program.chunk(state_r, es, buffer_r, st, program.eval_flag)
            total = st if total is None else jax.tree.map(jnp.add, total, st)
        return state_r, buffer_r, lrn.summarize(jax.device_get(total))

    def report(state_r, buffer_r, metrics, train_s, epoch_steps, train_summary, startup=None):
        s = lrn.unreplicate(state_r)
        extra = {"compile_s": compile_s, "program_source": program.chunk_source,
                 "reset_source": program.reset_source, "grad_steps": int(s.grad_steps),
                 "eval_episodes_run": int(metrics["episodes"])}
        if startup is not None:
            extra["startup_s"] = startup
        if train_summary is not None:
            extra.update(train_success_rate=train_summary.get("eval/episode_success", float("nan")),
                         train_return=train_summary.get("eval/episode_reward", float("nan")),
                         train_episodes=int(train_summary["episodes"]))
        if devices > 1:
            extra["devices_in_sync"] = _in_sync(state_r)
        m = dict(metrics)
        m["training/sps"] = epoch_steps / train_s if train_s > 0 else float("nan")
        if train_summary is not None:
            for k in ("training/critic_loss", "training/actor_loss"):
                if k in train_summary:
                    m[k] = train_summary[k]
        m["training/alpha"] = float(np.exp(s.log_alpha))
        policy = jax.device_get(lrn.policy_params(s))
        buf = jax.device_get(buffer_r) if cfg.save_replay_buffer else None
        sink(int(s.env_steps), m, policy=policy, learner_state=jax.device_get(s), replay_buffer=buf, extra=extra)
        return policy

    start_epoch = sink.epoch + 1
    state_r, buffer_r, metrics = evaluate(state_r, buffer_r, start_epoch)
    clock.lap("first_evaluation")  # before report() writes the step-0 checkpoint
    policy = report(state_r, buffer_r, metrics, 0.0, 0, None, startup=clock.summary())
    print(clock.line(), file=sys.stderr, flush=True)
    for epoch in range(start_epoch + 1, start_epoch + 1 + epochs):
        stats = program.zero_stats(learner, env_state)
        bar = _bar(plan.env_steps_per_epoch, f"epoch {epoch}/{cfg.epochs}", progress)
        t = time.perf_counter()
        for _ in range(plan.calls_per_epoch):
            state_r, env_state, buffer_r, stats = program.chunk(state_r, env_state, buffer_r, stats,
                                                                program.train_flag)
            if bar is not None:
                jax.block_until_ready(stats.updates)
                bar.update(plan.env_steps_per_epoch // plan.calls_per_epoch)
        jax.block_until_ready(state_r.env_steps)
        train_s = time.perf_counter() - t
        if bar is not None:
            bar.close()
        train_summary = lrn.summarize(jax.device_get(stats))
        state_r, buffer_r, metrics = evaluate(state_r, buffer_r, epoch)
        policy = report(state_r, buffer_r, metrics, train_s, plan.env_steps_per_epoch, train_summary)
    return policy


def _in_sync(state_r) -> bool:
    from pushjax.training.sac import replicas_identical  # noqa: PLC0415

    return replicas_identical((state_r.policy_params, state_r.q_params, state_r.target_q_params, state_r.log_alpha))

