"""Warm start (``--init-from CHECKPOINT``): a new run whose networks start from a checkpoint.

For fine-tuning: a policy trained on one family of shapes (or one object) trains on, from its
parameters, on another. Unlike ``--resume``, the new run has its own configuration (objects,
run length, seed, learner settings) and starts at step 0 with an empty replay buffer; only the
networks carry over:

* a checkpoint with the pushjax learner's state (``RUN/last``; ``RUN/best`` is policy-only):
  the actor, both critics and their targets and the observation normalizer, and log-alpha when
  both runs learn alpha (``--alpha auto``; otherwise this run's alpha). The optimizer states,
  step counters and random key start fresh, so optimizer settings may differ. The critics
  estimate the source's returns: with another reward they need time to relearn;
* a policy-only checkpoint (``RUN/best``, ``RUN/final``, the shipped ``checkpoints/``) or one
  of ``--algo brax``: the actor and the normalizer; the critics start fresh (they then learn
  from the warm actor's data before their gradients steer it much: expect a dip at first).

Both runs must have the same observation layout (Eq. 4 plus the task's optional terms, by name),
action size and hidden sizes, and, when the critics carry over, the same critic LayerNorm;
``check`` names what differs in one line.
"""
from __future__ import annotations

import pathlib

from pushjax.config import ConfigError, TrainConfig, train_config_from_dict
from pushjax.task import observation_names
from pushjax.training import checkpoint as ckpt

LEARNER = "learner"   # check(): actor, critics and normalizer carry over
POLICY = "policy"     # check(): actor and normalizer only


def _option(term: str) -> str:
    """The train.py option that adds an observation term (``pushjax.task.observation_names``)."""
    if term in ("tx", "ty"):
        return "--randomize-target"
    if term in ("cos_psi", "sin_psi"):
        return "--observe-object-yaw"
    return "--observe-object-shape" if term.startswith("shape_") else term


def _source(d: pathlib.Path) -> tuple[dict, TrainConfig]:
    try:
        meta = ckpt.read_meta(d)
        return meta, train_config_from_dict(meta["config"])
    except ckpt.CheckpointError as exc:
        hint = " (pass RUN/last or RUN/best, not the run directory)" if (d / "last").is_dir() else ""
        raise ConfigError(f"--init-from: {exc}{hint}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"--init-from {d}: its configuration does not parse ({exc})") from None


def carries(directory: str | pathlib.Path, src: TrainConfig) -> str:
    """``LEARNER`` when ``directory`` holds the pushjax learner's state, else ``POLICY``."""
    return LEARNER if src.algo == "pushjax" and (pathlib.Path(directory) / ckpt.LEARNER).is_file() else POLICY


def check(cfg: TrainConfig, directory: str | pathlib.Path) -> str:
    """What ``directory`` gives a run of ``cfg``: ``LEARNER`` or ``POLICY``. Reads the metadata
    only; raises ConfigError (one line) when it is not a checkpoint or does not fit."""
    d = pathlib.Path(directory)
    meta, src = _source(d)
    what = carries(d, src)
    theirs = tuple(meta.get("observation_names") or observation_names(src.env.task))
    mine = observation_names(cfg.env.task)
    differs = []
    if theirs != mine:
        options = sorted({_option(n) for n in set(theirs) ^ set(mine)})
        differs.append(f"observation ({len(theirs)} terms there, {len(mine)} here: "
                       f"match {', '.join(options) or 'the observation options'} of that run)")
    if int(meta["action_size"]) != cfg.env.task.action_size:
        differs.append("action size")
    if tuple(src.sac.hidden_sizes) != tuple(cfg.sac.hidden_sizes):
        differs.append(f"--hidden ({','.join(map(str, src.sac.hidden_sizes))} there)")
    if what == LEARNER and bool(src.sac.critic_layer_norm) != bool(cfg.sac.critic_layer_norm):
        differs.append("--critic-layer-norm")
    if differs:
        raise ConfigError(f"--init-from {d} does not fit this run: {'; '.join(differs)}")
    return what


def arm_note(cfg: TrainConfig, directory: str | pathlib.Path) -> str | None:
    """A one-line note when ``directory``'s run had another arm (servo profile) or pusher height
    than ``cfg``: a fine-tune then learns on a different arm (every checkpoint before 2026-12-18
    was trained on ``velocity_acceleration``; the default is now ``synchronized``). None if alike."""
    _, src = _source(pathlib.Path(directory))
    a, b = src.env.task, cfg.env.task
    parts = []
    if a.servo_profile != b.servo_profile:
        parts.append(f"arm {a.servo_profile} -> {b.servo_profile} (--servo-profile)")
    if a.pusher_height_m != b.pusher_height_m:
        parts.append(f"pusher height {a.pusher_height_m} -> {b.pusher_height_m} m (--pusher-height)")
    return f"note: --init-from {directory} was trained with another {'; '.join(parts)}" if parts else None


def apply(state, directory: str | pathlib.Path, learn_alpha: bool):
    """``state`` (a fresh, unreplicated LearnerState) with the networks of ``directory``'s
    checkpoint (see the module docstring; ``learn_alpha``: this run learns alpha). Only the
    carried parts are read, so the optimizer settings may differ; raises CheckpointError when a
    part does not fit."""
    d = pathlib.Path(directory)
    src = train_config_from_dict(ckpt.read_meta(d)["config"])
    if carries(d, src) == LEARNER:
        raw = ckpt.load_learner_state(d)
        parts = ["policy_params", "q_params", "target_q_params", "normalizer"]
        if learn_alpha and src.sac.alpha is None:
            parts.append("log_alpha")
        missing = [p for p in parts if p not in raw]
        if missing:
            raise ckpt.CheckpointError(f"checkpoint {d}: its learner state lacks {', '.join(missing)}")
        return state.replace(**{p: ckpt.restore(getattr(state, p), raw[p], p) for p in parts})
    normalizer, policy = ckpt.load(d).params
    return state.replace(normalizer=ckpt.restore(state.normalizer, normalizer, "normalizer"),
                         policy_params=ckpt.restore(state.policy_params, policy, "policy"))
