"""One training run: SAC on PushEnv, with per-epoch evaluation, logs and checkpoints.

``train(cfg, run_dir)`` runs the learner ``cfg.algo`` names:

* ``"pushjax"`` (default): ``pushjax.training.learner``, one compiled program for prefill,
  training and evaluation;
* ``"brax"``: Brax's ``sac.train`` (``pushjax.training.brax_sac``), the design card's
  reference, kept callable so that both can be timed side by side.

Both report to the same ``EpochSink``: an evaluation before training, then one after each
epoch, each written to ``metrics.jsonl`` / TensorBoard, ``RUN/last`` (with the learner state)
and, when it is the best so far, ``RUN/best``; ``RUN/final`` at the end.

What ``--resume`` restores: the whole learner state (policy, normalizer, critics and targets,
log-alpha, optimizer states, step counters, random key) and, with ``save_replay_buffer``
(pushjax learner), the replay buffer; otherwise the buffer refills from the environments. The
environments' in-flight episodes restart. ``cfg.init_from`` (``--init-from``) is the other way
to start from a checkpoint: a new run, only the networks carried over
(``pushjax.training.warm_start``).
"""
from __future__ import annotations

import json
import os
import pathlib
import sys
from dataclasses import dataclass

import jax

from pushjax.config import ConfigError, TrainConfig, to_dict
from pushjax.training import checkpoint as ckpt
from pushjax.training.logs import RunLogger, epoch_record


@dataclass(frozen=True)
class TrainResult:
    run_dir: pathlib.Path
    final_success_rate: float
    env_steps: int
    wall_s: float
    records: tuple


@dataclass(frozen=True)
class ResumePoint:
    env_steps: int
    epoch: int
    learner_state: dict            # state dict (restore into a template)
    replay_buffer: dict | None     # state dict, or None
    best_success: float


def resume_point(resume_dir: pathlib.Path) -> ResumePoint:
    last = resume_dir / "last"
    meta = ckpt.read_meta(last)
    best = -1.0
    try:
        best = float(ckpt.read_meta(resume_dir / "best")["success_rate"])
    except (ckpt.CheckpointError, KeyError, TypeError, ValueError):
        pass
    return ResumePoint(int(meta["env_steps"]), int(meta["epoch"]), ckpt.load_learner_state(last),
                       ckpt.load_replay_buffer(last), best)


class EpochSink:
    """Receives each evaluation: logs it and writes RUN/last (and RUN/best)."""

    def __init__(self, cfg: TrainConfig, run_dir: pathlib.Path, logger: RunLogger, devices: int,
                 start_epoch: int, start_step: int, best: float, resumed: bool):
        self.cfg, self.run_dir, self.logger, self.devices = cfg, run_dir, logger, devices
        self.epoch = start_epoch - 1
        self.start_step, self.start_epoch, self.resumed = start_step, start_epoch, resumed
        # RUN/best: the policy of the best evaluation so far (first of equals), from the first
        # trained epoch on; runs can collapse after their peak, and RUN/last and RUN/final hold only the latest.
        self.best = best
        self.records: list[dict] = []

    def __call__(self, step: int, metrics: dict, *, policy=None, learner_state=None, replay_buffer=None,
                 extra: dict | None = None) -> dict:
        step = max(int(step), self.start_step)
        self.epoch += 1
        rec = epoch_record(step, metrics, self.logger.elapsed(), self.epoch)
        if self.resumed and self.epoch == self.start_epoch:
            rec["resumed"] = True  # the re-evaluation of the restored policy
        rec["devices"] = self.devices
        rec.update(extra or {})
        stats = jax.local_devices()[0].memory_stats() or {}
        if "peak_bytes_in_use" in stats:
            rec["peak_device_mem_gb"] = round(stats["peak_bytes_in_use"] / 2**30, 3)
        self.records.append(rec)
        self.logger.log(rec)
        if policy is not None and jax.process_index() == 0:  # one writer when several hosts train
            meta = {"success_rate": rec["success_rate"], "devices": self.devices}
            ckpt.save(self.run_dir / "last", self.cfg, policy, env_steps=step, epoch=self.epoch,
                      learner_state=learner_state, replay_buffer=replay_buffer, extra=meta)
            if self.cfg.keep_epochs:  # a --resume re-evaluates (and rewrites) its first epoch: same policy
                ckpt.save(self.run_dir / "epochs" / f"{self.epoch:03d}", self.cfg, policy, env_steps=step,
                          epoch=self.epoch, extra=meta)
            # Not the evaluation before training / of the restored policy (start_epoch).
            if self.epoch > self.start_epoch and rec["success_rate"] > self.best:
                self.best = rec["success_rate"]
                ckpt.save(self.run_dir / "best", self.cfg, policy, env_steps=step, epoch=self.epoch, extra=meta)
        return rec


RUN_LOCK = ".lock"  # in the run directory: held (flock) by the process training into it


class RunDirInUse(ConfigError):
    """Another process trains into this run directory (which must then be left alone)."""


def lock_run_dir(run_dir: pathlib.Path):
    """An exclusive lock on ``run_dir`` for this process (released when the returned file is
    closed or the process ends, however it ends); RunDirInUse, naming the holder's pid, when
    another process trains there (a --resume of a run still training, two runs with one --out:
    their checkpoints and metrics.jsonl would interleave). None where there is no flock, or
    the filesystem does not lock (NFS without lockd, Lustre without flock): a warning, no lock."""
    try:
        import fcntl  # noqa: PLC0415
    except ImportError:  # not POSIX
        return None
    f = open(run_dir / RUN_LOCK, "a+")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        f.seek(0)
        pid = f.read().strip()
        f.close()
        raise RunDirInUse(f"{run_dir} is in use by another training process{f' (pid {pid})' if pid else ''}: "
                          "wait for it to finish or stop it first") from None
    except OSError as exc:
        f.close()
        print(f"warning: cannot lock {run_dir} ({exc.strerror or exc}); training without the lock",
              file=sys.stderr)
        return None
    f.seek(0)
    f.truncate()
    f.write(f"{os.getpid()}\n")
    f.flush()
    return f


def train(cfg: TrainConfig, run_dir: str | pathlib.Path, *, resume_dir: str | pathlib.Path | None = None,
          quiet: bool = False, started_at: float | None = None) -> TrainResult:
    """Train; ``started_at`` (``time.time()``, default now) is the origin of the logged wall_s
    (train.py passes its process start, so wall_s includes imports, model load and compile)."""
    cfg = cfg.validate()
    run_dir = pathlib.Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    # Held until train returns; one lock per run: the processes of a multi-process run share it.
    lock = lock_run_dir(run_dir) if jax.process_index() == 0 else None  # noqa: F841
    resume = resume_point(pathlib.Path(resume_dir)) if resume_dir is not None else None
    warm = None  # --init-from: which checkpoint, what carries over (recorded in config.json)
    if resume is None and cfg.init_from is not None:
        from pushjax.training import warm_start  # noqa: PLC0415

        carries = warm_start.check(cfg, cfg.init_from)  # one-line ConfigError when it does not fit
        source = ckpt.read_meta(cfg.init_from)
        warm = {"path": cfg.init_from, "carries": carries, "env_steps": source.get("env_steps"),
                "created": source.get("created")}
    start_step, start_epoch = (resume.env_steps, resume.epoch) if resume else (0, 0)
    devices = cfg.devices or jax.local_device_count()
    if devices > jax.local_device_count():
        raise ConfigError(f"--devices {devices}: this machine has {jax.local_device_count()} "
                          f"({jax.devices()[0].device_kind})")
    if cfg.num_envs % devices:
        raise ConfigError(f"--num-envs ({cfg.num_envs}) must be a multiple of the device count ({devices})")
    remaining_epochs = cfg.epochs - start_epoch
    remaining_steps = cfg.total_steps - start_step
    if remaining_epochs < 1 or remaining_steps < 1:
        raise ConfigError(f"nothing left to train: the run is at epoch {start_epoch} / step {start_step:,}; to "
                          f"extend it pass --epochs > {start_epoch} and --total-steps > {start_step:,}")
    (run_dir / "config.json").write_text(json.dumps(
        {"config": to_dict(cfg), "devices": devices, "device_kind": jax.devices()[0].device_kind,
         "backend": jax.default_backend(), "resumed_from": str(resume_dir) if resume_dir else None,
         "start_step": start_step, "warm_start": warm, "versions": ckpt.package_versions()}, indent=2))

    logger = RunLogger(run_dir, cfg.total_steps, cfg.epochs, start_step, quiet=quiet, t0=started_at)
    sink = EpochSink(cfg, run_dir, logger, devices, start_epoch, start_step,
                     resume.best_success if resume else -1.0, resumed=resume is not None)
    try:
        if cfg.algo == "brax":
            from pushjax.training import brax_sac  # noqa: PLC0415
            final_policy = brax_sac.run(cfg, devices, remaining_steps, remaining_epochs, resume, sink,
                                         started_at=logger.t0)
        else:
            from pushjax.training import pushjax_sac  # noqa: PLC0415
            final_policy = pushjax_sac.run(cfg, devices, remaining_steps, remaining_epochs, resume, sink,
                                           progress=not quiet, started_at=logger.t0)
    finally:
        logger.close()
    final = sink.records[-1] if sink.records else {}
    ckpt.save(run_dir / "final", cfg, final_policy, env_steps=final.get("env_steps", 0),
              epoch=final.get("epoch", 0), extra={"success_rate": final.get("success_rate"), "devices": devices})
    return TrainResult(run_dir, float(final.get("success_rate", float("nan"))), int(final.get("env_steps", 0)),
                       logger.elapsed(), tuple(sink.records))


def replicas_identical(trees) -> bool:
    """True when every device holds bit-identical values of every leaf of ``trees`` (leading
    axis = device); data-parallel SAC keeps the parameters so by averaging gradients."""
    import numpy as np  # noqa: PLC0415

    return all(bool(np.all(np.asarray(x) == np.asarray(x)[0:1])) for x in jax.tree.leaves(trees))
