"""Warm start (``--init-from DIR``): a new run whose networks start from another run's checkpoint.

For fine-tuning: a policy trained on one family of shapes (or one object) trained on, from its
parameters, on another. Unlike ``--resume``, the new run has its own configuration (objects,
rewards, run length, seed) and starts at step 0 with an empty replay buffer; only the networks
carry over:

* a checkpoint with the learner state (``RUN/last``; ``RUN/best`` is policy-only): the actor,
  both critics and their targets and the observation normalizer, and log-alpha when this run
  learns alpha (``--alpha auto``; a fixed ``--alpha`` keeps this run's value). The optimizer
  states, step counters and random key start fresh;
* a policy-only checkpoint (``RUN/best``, ``RUN/final``, the shipped ``checkpoints/``): the
  actor and the normalizer; the critics start fresh (they then learn from the warm actor's
  data before their gradients steer it much: expect a dip in the first epochs).

Both runs must have the same observation and action layout (Eq. 4 plus the task's optional
terms) and the same network sizes; ``check`` says which differs in one line.
"""
from __future__ import annotations

import pathlib

from pushjax.config import ConfigError, TrainConfig, train_config_from_dict
from pushjax.training import checkpoint as ckpt

LEARNER = "learner"   # check(): the source holds the whole learner state
POLICY = "policy"     # check(): the source holds the actor and normalizer only


def check(cfg: TrainConfig, directory: str | pathlib.Path) -> str:
    """What ``directory`` can give a run of ``cfg``: ``LEARNER`` or ``POLICY``. Reads the
    metadata only; raises ConfigError (one line) when it is not a checkpoint or does not fit."""
    d = pathlib.Path(directory)
    try:
        meta = ckpt.read_meta(d)
        src = train_config_from_dict(meta["config"])
    except ckpt.CheckpointError as exc:
        raise ConfigError(f"--init-from: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"--init-from {d}: its configuration does not parse ({exc})") from None
    mine = cfg.env.task
    differs = [what for what, a, b in (
        ("observation size", int(meta["observation_size"]), mine.observation_size),
        ("action size", int(meta["action_size"]), mine.action_size),
        ("--hidden", tuple(src.sac.hidden_sizes), tuple(cfg.sac.hidden_sizes)),
        ("--critic-layer-norm", bool(src.sac.critic_layer_norm), bool(cfg.sac.critic_layer_norm)),
    ) if a != b]
    if differs:
        hint = ("match --randomize-target / --observe-object-yaw / --observe-object-shape of that run"
                if "observation size" in differs else "use that run's network sizes")
        raise ConfigError(f"--init-from {d}: its {', '.join(differs)} differ from this run's; {hint}")
    return LEARNER if (d / ckpt.LEARNER).is_file() else POLICY


def apply(state, directory: str | pathlib.Path, learn_alpha: bool):
    """``state`` (a fresh, unreplicated LearnerState) with the networks of ``directory``'s
    checkpoint (see the module docstring for what carries over; ``learn_alpha``: this run learns
    alpha, so it starts from the source's); raises CheckpointError when a file does not fit."""
    d = pathlib.Path(directory)
    if (d / ckpt.LEARNER).is_file():
        src = ckpt.restore(state, ckpt.load_learner_state(d), "learner state")
        return state.replace(policy_params=src.policy_params, q_params=src.q_params,
                             target_q_params=src.target_q_params, normalizer=src.normalizer,
                             log_alpha=src.log_alpha if learn_alpha else state.log_alpha)
    normalizer, policy = ckpt.load(d).params
    return state.replace(normalizer=ckpt.restore(state.normalizer, normalizer, "normalizer"),
                         policy_params=ckpt.restore(state.policy_params, policy, "policy"))
