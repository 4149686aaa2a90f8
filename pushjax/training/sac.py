"""One training run: Brax SAC on PushEnv, with per-epoch evaluation, logs and checkpoints.

``train(cfg, run_dir)`` calls ``brax.training.agents.sac.train.train`` once. The entropy
coefficient (fixed, the paper's 0.2, or learned), resuming from a full learner state and
per-epoch checkpoints of that state are handled by ``brax_hooks.sac_hooks``.

Epochs: Brax's ``num_evals`` = epochs + 1 (an evaluation before training, then one after
each epoch); each evaluation runs ``eval_episodes`` deterministic episodes (the actor's
mode) on fresh randomized episodes.

What ``--resume`` restores: policy, normalizer, both critics and their targets, log-alpha,
the three optimizer states, the env-step and gradient-step counters. What it does not: the
replay buffer (refilled with ``min_replay_size`` fresh transitions) and the environments'
in-flight episodes (all restart).
"""
from __future__ import annotations

import dataclasses
import json
import pathlib
import time
from dataclasses import dataclass

from pushjax.training import brax_hooks  # installs the jax shim before brax is imported
from pushjax.training import checkpoint as ckpt
from pushjax.training.logs import RunLogger, epoch_record
from pushjax.training.networks import network_factory

import jax
from brax.training.agents.sac import train as sac_train

from pushjax.config import ConfigError, TrainConfig, to_dict
from pushjax.mjx_env import PushEnv
from pushjax.wrappers import wrap_for_training


@dataclass(frozen=True)
class TrainResult:
    run_dir: pathlib.Path
    final_success_rate: float
    env_steps: int
    wall_s: float
    records: tuple


def resume_point(resume_dir: pathlib.Path) -> tuple[TrainConfig, dict, object]:
    """(config, metadata, learner state) of the last checkpoint of a run directory."""
    last = resume_dir / "last"
    meta = ckpt.read_meta(last)
    state = ckpt.load_learner_state(last)
    cfg = ckpt.load(last).config
    return cfg, meta, state


def train(cfg: TrainConfig, run_dir: str | pathlib.Path, *, resume_dir: str | pathlib.Path | None = None,
          quiet: bool = False, started_at: float | None = None) -> TrainResult:
    """Train; ``started_at`` (``time.time()``, default now) is the origin of the logged wall_s
    (train.py passes its process start, so wall_s includes imports, model load and compile)."""
    cfg = cfg.validate()
    run_dir = pathlib.Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    initial_state, start_step, start_epoch = None, 0, 0
    if resume_dir is not None:
        rcfg, meta, initial_state = resume_point(pathlib.Path(resume_dir))
        if rcfg.env.task.observation_size != cfg.env.task.observation_size:
            raise ConfigError("the run to resume has a different observation size than this configuration")
        start_step, start_epoch = int(meta["env_steps"]), int(meta["epoch"])
    devices = cfg.devices or jax.local_device_count()
    if cfg.num_envs % devices:
        raise ConfigError(f"--num-envs ({cfg.num_envs}) must be a multiple of the device count ({devices})")
    remaining_epochs = cfg.epochs - start_epoch
    remaining_steps = cfg.total_steps - start_step
    if remaining_epochs < 1 or remaining_steps < 1:
        raise ConfigError(f"nothing left to train: the run is at epoch {start_epoch} / step {start_step:,}")
    (run_dir / "config.json").write_text(json.dumps(
        {"config": to_dict(cfg), "devices": devices, "device_kind": jax.devices()[0].device_kind,
         "backend": jax.default_backend(), "resumed_from": str(resume_dir) if resume_dir else None,
         "start_step": start_step, "versions": ckpt.package_versions()}, indent=2))

    env = PushEnv(cfg.env, max_worlds=max(cfg.num_envs // devices, cfg.eval_episodes))
    logger = RunLogger(run_dir, cfg.total_steps, cfg.epochs, start_step, quiet=quiet, t0=started_at)
    records: list[dict] = []
    epoch_counter = [start_epoch - 1]
    # RUN/best: the policy of the best evaluation so far (first of equals; from the first
    # epoch on: the evaluation before training has no learner state yet); runs can collapse
    # after their peak (BENCHMARKS.md), and RUN/last and RUN/final hold only the latest.
    best = [-1.0]
    if resume_dir is not None:
        try:
            best[0] = float(ckpt.read_meta(pathlib.Path(resume_dir) / "best")["success_rate"])
        except (ckpt.CheckpointError, KeyError, TypeError, ValueError):
            pass

    def progress(step: int, metrics: dict) -> None:
        # Brax reports its evaluation before training as step 0 even when resuming; that
        # evaluation is of the restored policy, at start_step (logging 0 would also write
        # env_steps 0 into the "last" checkpoint's metadata).
        step = max(int(step), start_step)
        epoch_counter[0] += 1
        rec = epoch_record(step, metrics, logger.elapsed(), epoch_counter[0])
        if resume_dir is not None and epoch_counter[0] == start_epoch:
            rec["resumed"] = True  # the re-evaluation of the restored policy
        rec["devices"] = devices
        stats = jax.local_devices()[0].memory_stats() or {}
        if "peak_bytes_in_use" in stats:
            rec["peak_device_mem_gb"] = round(stats["peak_bytes_in_use"] / 2**30, 3)
        records.append(rec)
        logger.log(rec)
        if recorder.training_state is not None:
            if devices > 1:
                rec["devices_in_sync"] = replicas_identical(recorder.training_state)
            state = recorder.unreplicated()
            params = (state.normalizer_params, state.policy_params)
            extra = {"success_rate": rec["success_rate"], "devices": devices}
            ckpt.save(run_dir / "last", cfg, params, env_steps=step, epoch=epoch_counter[0],
                      learner_state=state, extra=extra)
            if rec["success_rate"] > best[0]:
                best[0] = rec["success_rate"]
                ckpt.save(run_dir / "best", cfg, params, env_steps=step, epoch=epoch_counter[0], extra=extra)

    sac = cfg.sac
    with brax_hooks.sac_hooks(sac.alpha, initial_state) as recorder:
        make_policy, params, _ = sac_train.train(
            environment=env,
            num_timesteps=remaining_steps,
            episode_length=cfg.env.task.max_steps,
            wrap_env_fn=wrap_for_training,
            num_envs=cfg.num_envs,
            num_eval_envs=cfg.eval_episodes,
            learning_rate=sac.learning_rate,
            discounting=sac.discount,
            seed=cfg.seed,
            batch_size=sac.batch_size,
            num_evals=remaining_epochs + 1,
            normalize_observations=sac.normalize_observations,
            max_devices_per_host=cfg.devices,
            reward_scaling=sac.reward_scaling,
            tau=sac.tau,
            min_replay_size=sac.min_replay_size,
            max_replay_size=sac.replay_buffer_size,
            grad_updates_per_step=sac.grad_updates_per_step,
            deterministic_eval=True,
            network_factory=network_factory(sac),
            progress_fn=progress,
        )
    logger.close()
    final = records[-1] if records else {}
    ckpt.save(run_dir / "final", cfg, params, env_steps=final.get("env_steps", 0),
              epoch=final.get("epoch", 0), extra={"success_rate": final.get("success_rate"), "devices": devices})
    return TrainResult(run_dir, float(final.get("success_rate", float("nan"))), int(final.get("env_steps", 0)),
                       logger.elapsed(), tuple(records))


def replicas_identical(replicated_state) -> bool:
    """True when every device holds bit-identical parameters (data-parallel SAC keeps them so
    by averaging gradients across devices)."""
    import numpy as np  # noqa: PLC0415

    leaves = jax.tree.leaves((replicated_state.policy_params, replicated_state.q_params,
                              replicated_state.target_q_params, replicated_state.alpha_params))
    return all(bool(np.all(np.asarray(x) == np.asarray(x)[0:1])) for x in leaves)


def with_overrides(cfg: TrainConfig, **kw) -> TrainConfig:
    return dataclasses.replace(cfg, **kw)
