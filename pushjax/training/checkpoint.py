"""Checkpoints: one directory per checkpoint, written atomically.

Layout of ``DIR``:
  checkpoint.json     format marker, full TrainConfig, observation/action specification,
                      env steps, epoch, device, package versions (written last: a directory
                      without it is not a checkpoint)
  policy.pkl          (normalizer_params, policy_params) as numpy arrays: all that is needed
                      to act (shipped checkpoints hold only this and checkpoint.json)
  learner_state.pkl   the whole Brax SAC TrainingState (policy, critics, target critics,
                      log-alpha, optimizer states, step counters) for ``--resume``

Every file is written to a temporary name in the same directory and renamed into place.
"""
from __future__ import annotations

import datetime
import importlib.metadata
import json
import os
import pathlib
import pickle
import platform
from dataclasses import dataclass
from typing import Any

import jax
import numpy as np

from pushjax.atomic import atomic_write
from pushjax.config import TrainConfig, to_dict, train_config_from_dict
from pushjax.task import observation_names

FORMAT = "pushjax-checkpoint"
VERSION = 1
META = "checkpoint.json"
POLICY = "policy.pkl"
LEARNER = "learner_state.pkl"
ACTION_NAMES = ("dx", "dy", "dtheta")
_PACKAGES = ("jax", "jaxlib", "brax", "mujoco", "mujoco-mjx", "flax", "optax", "numpy", "mink")


class CheckpointError(RuntimeError):
    """A checkpoint is missing, unreadable, corrupt or does not fit; the message says which."""


def package_versions() -> dict:
    out = {"python": platform.python_version()}
    for p in _PACKAGES:
        try:
            out[p] = importlib.metadata.version(p)
        except importlib.metadata.PackageNotFoundError:
            out[p] = None
    return out


def to_numpy(tree: Any) -> Any:
    return jax.tree.map(np.asarray, jax.device_get(tree))


def save(directory: str | os.PathLike, cfg: TrainConfig, policy_params: Any, *,
         env_steps: int, epoch: int, learner_state: Any = None, extra: dict | None = None) -> pathlib.Path:
    """Write a checkpoint directory; ``policy_params`` = (normalizer_params, policy_params)."""
    d = pathlib.Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    atomic_write(d / POLICY, pickle.dumps(to_numpy(policy_params)))
    if learner_state is not None:
        atomic_write(d / LEARNER, pickle.dumps(to_numpy(learner_state)))
    meta = {
        "format": FORMAT, "version": VERSION,
        "config": to_dict(cfg),
        "observation_size": cfg.env.task.observation_size,
        "action_size": cfg.env.task.action_size,
        "observation_names": list(observation_names(cfg.env.task)),
        "action_names": list(ACTION_NAMES),
        "env_steps": int(env_steps), "epoch": int(epoch),
        "device": f"{jax.default_backend()}: {jax.devices()[0].device_kind}",
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "versions": package_versions(),
        **(extra or {}),
    }
    atomic_write(d / META, json.dumps(meta, indent=2).encode())
    return d


@dataclass(frozen=True)
class Checkpoint:
    path: pathlib.Path
    meta: dict
    config: TrainConfig
    params: Any        # (normalizer_params, policy_params)

    @property
    def observation_size(self) -> int:
        return int(self.meta["observation_size"])

    @property
    def action_size(self) -> int:
        return int(self.meta["action_size"])


def read_meta(directory: str | os.PathLike) -> dict:
    d = pathlib.Path(directory)
    if not d.exists():
        raise CheckpointError(f"checkpoint {d} does not exist")
    if not d.is_dir():
        raise CheckpointError(f"checkpoint {d} is not a directory (pass the checkpoint directory)")
    meta_path = d / META
    if not meta_path.is_file():
        raise CheckpointError(f"{d} is not a pushjax checkpoint: it has no {META}")
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"checkpoint {d}: {META} is unreadable or corrupt ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"checkpoint {d}: {META} is not a {FORMAT} file")
    if meta.get("version") != VERSION:
        raise CheckpointError(f"checkpoint {d}: format version {meta.get('version')} is not supported (want {VERSION})")
    for key in ("config", "observation_size", "action_size"):
        if key not in meta:
            raise CheckpointError(f"checkpoint {d}: {META} lacks '{key}'")
    return meta


def _load_pickle(path: pathlib.Path, what: str) -> Any:
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path.parent}: {what} file {path.name} is missing")
    try:
        return pickle.loads(path.read_bytes())
    except Exception as exc:  # truncated or foreign file
        raise CheckpointError(f"checkpoint {path.parent}: {path.name} is corrupt ({type(exc).__name__})") from None


def load(directory: str | os.PathLike) -> Checkpoint:
    """Read a checkpoint (config + policy parameters); raises CheckpointError."""
    d = pathlib.Path(directory)
    meta = read_meta(d)
    try:
        cfg = train_config_from_dict(meta["config"])
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {d}: its configuration does not parse ({exc})") from None
    params = _load_pickle(d / POLICY, "policy")
    if not (isinstance(params, (tuple, list)) and len(params) == 2):
        raise CheckpointError(f"checkpoint {d}: {POLICY} does not hold (normalizer, policy) parameters")
    if cfg.env.task.observation_size != meta["observation_size"]:
        raise CheckpointError(f"checkpoint {d}: observation size in config and metadata disagree")
    return Checkpoint(d, meta, cfg, tuple(params))


def load_learner_state(directory: str | os.PathLike) -> Any:
    return _load_pickle(pathlib.Path(directory) / LEARNER, "learner-state")
