"""``--algo brax``: Brax's own ``sac.train``, the design card's reference learner.

Kept callable so that it and pushjax's learner can be timed side by side (BENCHMARKS.md).
The fixed entropy coefficient, resume and the per-epoch learner state come from
``brax_hooks.sac_hooks`` (version-checked patches of Brax 0.14). Brax drops time-limit
truncated transitions from its critic loss (``q_error *= 1 - truncation``); pushjax's
learner bootstraps through them.
"""
from __future__ import annotations

import sys

from pushjax.training import brax_hooks  # installs the jax shim before brax is imported
from pushjax.training.logs import StartupClock
from pushjax.training.networks import network_factory

from brax.training.agents.sac import train as sac_train

from pushjax.config import TrainConfig
from pushjax.mjx_env import PushEnv
from pushjax.wrappers import wrap_for_training


def run(cfg: TrainConfig, devices: int, steps: int, epochs: int, resume, sink,
        started_at: float | None = None) -> tuple:
    """Train ``steps`` env steps in ``epochs`` epochs, reporting to ``sink``; returns the final
    (normalizer, policy) parameters. The first record's ``startup_s`` splits the seconds before
    Brax's first evaluation into ``setup`` (from ``started_at``, the process start), ``environment``
    (the scene and MJX model) and ``compile_and_first_evaluation`` (inside ``sac.train``: Brax
    compiles and runs its programs there without telling them apart)."""
    from pushjax.training.sac import replicas_identical  # noqa: PLC0415

    clock = StartupClock(started_at)
    env = PushEnv(cfg.env, max_worlds=max(cfg.num_envs // devices, cfg.eval_episodes))
    clock.lap("environment")
    sac = cfg.sac
    with brax_hooks.sac_hooks(sac.alpha, resume.learner_state if resume else None) as recorder:
        def progress(step: int, metrics: dict) -> None:
            # Brax reports its evaluation before training as step 0, even when resuming.
            if recorder.training_state is None:
                clock.lap("compile_and_first_evaluation")
                print(clock.line(), file=sys.stderr, flush=True)
                sink(step, metrics, extra={"startup_s": clock.summary()})
                return
            extra = {"devices_in_sync": replicas_identical(recorder.param_trees())} if devices > 1 else {}
            state = recorder.unreplicated()
            sink(step, metrics, policy=(state.normalizer_params, state.policy_params), learner_state=state,
                 extra=extra)

        _, params, _ = sac_train.train(
            environment=env, num_timesteps=steps, episode_length=cfg.env.task.max_steps,
            wrap_env_fn=wrap_for_training, num_envs=cfg.num_envs, num_eval_envs=cfg.eval_episodes,
            learning_rate=sac.learning_rate, discounting=sac.discount, seed=cfg.seed,
            batch_size=sac.batch_size, num_evals=epochs + 1,
            normalize_observations=sac.normalize_observations, max_devices_per_host=cfg.devices,
            reward_scaling=sac.reward_scaling, tau=sac.tau, min_replay_size=sac.min_replay_size,
            max_replay_size=sac.replay_buffer_size, grad_updates_per_step=sac.grad_updates_per_step,
            deterministic_eval=True, network_factory=network_factory(sac), progress_fn=progress)
        recorder.check_fired()
    return tuple(params)

