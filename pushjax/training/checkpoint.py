"""Checkpoints: one directory per checkpoint, written atomically.

Layout of ``DIR``:
  checkpoint.json     format marker, full TrainConfig, observation/action specification,
                      env steps, epoch, device, package versions (written last: a directory
                      without it is not a checkpoint)
  policy.msgpack      {"normalizer": ..., "policy": ...}: the observation normalizer's and the
                      actor's parameters, all that is needed to act (shipped checkpoints hold
                      only this and checkpoint.json)
  learner_state.msgpack  the whole learner state for ``--resume`` (policy, critics, target
                      critics, log-alpha, optimizer states, step counters, random key)
  replay.msgpack      optional (``save_replay_buffer``): the replay buffer

The ``.msgpack`` files are ``flax.serialization`` state dicts: nested dicts of numpy arrays,
no Python classes, so they load whatever Brax or pushjax rename. A reader restores them into
a template of the right structure (``restore``). Checkpoints written before 2026-12-16 hold
``policy.pkl`` / ``learner_state.pkl`` (pickles of Brax classes): ``load`` still reads the
policy of those; the learner state of one cannot be resumed.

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

import flax.serialization
import jax
import numpy as np

from pushjax.atomic import atomic_write
from pushjax.errors import PushjaxError, first_line
from pushjax.config import TrainConfig, to_dict, train_config_from_dict
from pushjax.task import observation_names

FORMAT = "pushjax-checkpoint"
VERSION = 1
META = "checkpoint.json"
POLICY = "policy.msgpack"
LEARNER = "learner_state.msgpack"
REPLAY = "replay.msgpack"
LEGACY_POLICY = "policy.pkl"
ACTION_NAMES = ("dx", "dy", "dtheta")
_PACKAGES = ("jax", "jaxlib", "brax", "mujoco", "mujoco-mjx", "flax", "optax", "numpy", "mink")


class CheckpointError(PushjaxError, RuntimeError):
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


def state_bytes(tree: Any) -> bytes:
    """msgpack of ``tree``'s flax state dict (numpy arrays)."""
    return flax.serialization.msgpack_serialize(to_numpy(flax.serialization.to_state_dict(tree)))


def restore(template: Any, state: dict, what: str = "state") -> Any:
    """``state`` (a state dict) restored into ``template``'s structure, each leaf cast to the
    template's dtype; raises CheckpointError when they do not fit."""
    try:
        out = flax.serialization.from_state_dict(template, state)
        return jax.tree.map(lambda ref, x: np.asarray(x, dtype=np.asarray(ref).dtype).reshape(np.shape(ref)),
                            template, out)
    except (ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"the saved {what} does not fit this configuration ({first_line(exc)})") from None


def save(directory: str | os.PathLike, cfg: TrainConfig, policy_params: Any, *,
         env_steps: int, epoch: int, learner_state: Any = None, replay_buffer: Any = None,
         extra: dict | None = None) -> pathlib.Path:
    """Write a checkpoint directory; ``policy_params`` = (normalizer_params, policy_params)."""
    d = pathlib.Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    normalizer, policy = policy_params
    atomic_write(d / POLICY, state_bytes({"normalizer": normalizer, "policy": policy}))
    if learner_state is not None:
        atomic_write(d / LEARNER, state_bytes(learner_state))
    if replay_buffer is not None:
        atomic_write(d / REPLAY, state_bytes(replay_buffer))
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
    params: Any        # (normalizer state dict, policy parameters): nested dicts of arrays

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


def _read_state(path: pathlib.Path, what: str) -> dict:
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path.parent}: {what} file {path.name} is missing")
    try:
        state = flax.serialization.msgpack_restore(path.read_bytes())
    except Exception as exc:  # truncated or foreign file
        raise CheckpointError(f"checkpoint {path.parent}: {path.name} is corrupt ({type(exc).__name__}; a copy cut "
                              "short?): copy it again, or use another checkpoint (RUN/best, RUN/last)") from None
    if not isinstance(state, dict):
        raise CheckpointError(f"checkpoint {path.parent}: {path.name} does not hold a state dict")
    return state


def _legacy_policy(path: pathlib.Path) -> dict:
    """policy.pkl of a checkpoint written before 2026-12-16: a pickle of (Brax
    RunningStatisticsState, policy parameters), as the state dict of today's policy.msgpack."""
    try:
        normalizer, policy = pickle.loads(path.read_bytes())
    except Exception as exc:  # truncated, foreign, or Brax renamed the class
        raise CheckpointError(f"checkpoint {path.parent}: {path.name} is corrupt or from another Brax "
                              f"({type(exc).__name__})") from None
    return {"normalizer": flax.serialization.to_state_dict(normalizer), "policy": policy}


def load(directory: str | os.PathLike) -> Checkpoint:
    """Read a checkpoint (config + policy parameters); raises CheckpointError."""
    d = pathlib.Path(directory)
    meta = read_meta(d)
    try:
        cfg = train_config_from_dict(meta["config"])
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {d}: its configuration does not parse ({exc})") from None
    if not (d / POLICY).is_file() and (d / LEGACY_POLICY).is_file():
        state = _legacy_policy(d / LEGACY_POLICY)
    else:
        state = _read_state(d / POLICY, "policy")
    if set(state) != {"normalizer", "policy"}:
        raise CheckpointError(f"checkpoint {d}: {POLICY} does not hold normalizer and policy parameters")
    params = (state["normalizer"], state["policy"])
    if cfg.env.task.observation_size != meta["observation_size"]:
        raise CheckpointError(f"checkpoint {d}: observation size in config and metadata disagree")
    return Checkpoint(d, meta, cfg, tuple(params))


def load_learner_state(directory: str | os.PathLike) -> dict:
    """The learner state dict of a checkpoint (restore it into a template with ``restore``)."""
    d = pathlib.Path(directory)
    if not (d / LEARNER).is_file() and (d / "learner_state.pkl").is_file():
        raise CheckpointError(f"checkpoint {d}: its learner state is from before 2026-12-16 (learner_state.pkl, "
                              "a pickle of Brax classes) and cannot be resumed; its policy still loads")
    return _read_state(d / LEARNER, "learner-state")


def load_replay_buffer(directory: str | os.PathLike) -> dict | None:
    """The replay buffer state dict of a checkpoint, or None when it holds none."""
    path = pathlib.Path(directory) / REPLAY
    return _read_state(path, "replay-buffer") if path.is_file() else None
