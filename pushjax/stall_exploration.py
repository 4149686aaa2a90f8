"""Sampled actions once a deterministic policy has stalled (issue 17; evaluation and deployment).

``contact_family_ft30``'s failures from its home start are time-outs with the object at rest
(BENCHMARKS.md "The stalls are fixed points"): the pusher beside the object or pinned at the
workspace clip, the deterministic action the same every step because the observation is. A
SAC actor is a distribution; its mode is only the convention for evaluation.
``StallExploringPolicy`` keeps the mode while the object moves, and draws from the policy's own
tanh-Gaussian (pre-tanh standard deviation times ``StallExplorationConfig.temperature``) while
the episode has stalled: the object still and the pusher not closing on it over the last
``StallExplorationConfig.steps`` steps (``move_m``), short of the target. (A first version
without the pusher condition sampled through every approach, where the object is still too,
and made eval02_irregular topple more: BENCHMARKS.md "Sampled actions at stalls".)

Draws are reproducible: ``reset(key)`` starts an episode (eval.py passes the episode's key, so
episode i's noise is the same on every object, as its draw is; the robot loop
``fold_in(PRNGKey(seed), episode)``); step ``t``'s noise is
``normal(fold_in(fold_in(key, STALL_KEY), t))``. The trigger reads only the observation (Eq. 4's
d1, d2 and the object's xy), so the same wrapper runs in C MuJoCo evaluation and on the robot.
It compares d1 at the two ends of the window: a pusher backing off from the object or circling
it at a constant distance counts as stalled too (only closing in does not). On the robot the
object's xy is the tag's: tag jitter near ``move_m`` would keep the trigger off.

A second trigger, slow progress (``StallExplorationConfig.progress_steps``, ``progress_m``):
on the synchronized arm ``contact_family_sync`` fails vl07_irregular in a push / back-off
cycle (saturated actions toward the object for 1-3 steps, then away), the object creeping ~1 mm
a cycle, so it is never still and the first trigger rarely fires. Over the last
``progress_steps`` steps the object closing on the target (d2) by less than ``progress_m`` and
the pusher closing on the object (d1) by less than ``progress_m`` also counts as stalled
(BENCHMARKS.md "A second stall trigger: slow progress"). Its 1 cm is far above tag jitter.
"""
from __future__ import annotations

from collections import deque

import jax
import numpy as np

from pushjax.config import StallExplorationConfig, TaskConfig
from pushjax.task import observation_names

STALL_KEY = 7919  # fold_in constant: the exploration noise is independent of the episode draw


def object_still(object_xy_history, move_m: float) -> bool:
    """Whether every position in ``object_xy_history`` ((n, 2) m, oldest first) is within
    ``move_m`` of the last one."""
    xy = np.asarray(object_xy_history, float)
    return bool(np.max(np.linalg.norm(xy - xy[-1], axis=-1)) < move_m)


class StallExploringPolicy:
    """A ``NeuralPolicy`` that samples its own distribution while the object is stalled.

    ``act`` is per episode and stateful: call ``reset(key)`` at every episode start.
    ``sampled_steps`` counts the steps of this episode that sampled."""

    def __init__(self, policy, cfg: StallExplorationConfig, task: TaskConfig | None = None):
        """``task``: the task the policy runs in (its observation layout and success radius;
        default the policy's own). ``self.task`` stays the policy's own (its training settings)."""
        if not hasattr(policy, "sample"):
            raise TypeError(f"stall exploration needs a learned policy with a distribution, not {policy.name!r}")
        self.policy = policy
        self.cfg = cfg.validate()
        self.task = policy.task
        self.name = policy.name
        self.checkpoint = getattr(policy, "checkpoint", None)
        task = task or policy.task
        names = observation_names(task)
        self._d1, self._d2 = names.index("d1"), names.index("d2")
        self._px, self._py = names.index("px"), names.index("py")
        self._radius = float(task.success_radius_m)
        self._xy: deque = deque(maxlen=cfg.steps + 1)
        self._d1s: deque = deque(maxlen=max(cfg.steps, cfg.progress_steps) + 1)
        self._d2s: deque = deque(maxlen=cfg.progress_steps + 1)
        self._key = None
        self._t = 0
        self.sampled_steps = 0
        # compile the draw now, not at the first stall (on the robot: inside a 20 Hz tick)
        policy.sample(np.zeros(len(names), np.float32), jax.random.PRNGKey(0), cfg.temperature)

    def check_fits(self, task: TaskConfig) -> None:
        self.policy.check_fits(task)

    def reset(self, key) -> None:
        """Start an episode whose exploration noise derives from ``key`` (a JAX PRNG key)."""
        self._key = jax.random.fold_in(key, STALL_KEY)
        self._xy.clear()
        self._d1s.clear()
        self._d2s.clear()
        self._t = 0
        self.sampled_steps = 0

    def _record_and_check(self, obs) -> bool:
        """Record ``obs`` in the windows and say whether the episode has stalled, the object
        farther than the success radius from the target and either
        - still: over the last ``steps`` steps the object stayed within ``move_m`` and the
          pusher came no closer to it than ``move_m`` (d1), or
        - slow (``progress_steps`` > 0): over the last ``progress_steps`` steps the object came
          closer to the target (d2) and the pusher closer to the object (d1) by less than
          ``progress_m`` each.
        The d1 conditions keep the approach out: there the object is still too, but the pusher
        closes ~1-2 cm a step."""
        obs = np.asarray(obs)
        d1, d2 = float(obs[self._d1]), float(obs[self._d2])
        self._xy.append((float(obs[self._px]), float(obs[self._py])))
        self._d1s.append(d1)
        self._d2s.append(d2)
        if d2 <= self._radius:
            return False
        cfg, n = self.cfg, len(self._d1s)
        still = (len(self._xy) == self._xy.maxlen and self._d1s[n - cfg.steps - 1] - d1 < cfg.move_m
                 and object_still(self._xy, cfg.move_m))
        slow = (cfg.progress_steps > 0 and len(self._d2s) == self._d2s.maxlen
                and self._d2s[0] - d2 < cfg.progress_m
                and self._d1s[n - cfg.progress_steps - 1] - d1 < cfg.progress_m)
        return still or slow

    def act(self, obs, target_xy=None):
        if self._key is None:
            raise RuntimeError("StallExploringPolicy.act before reset(key)")
        t, self._t = self._t, self._t + 1
        if self._record_and_check(obs):
            self.sampled_steps += 1
            return self.policy.sample(obs, jax.random.fold_in(self._key, t), self.cfg.temperature)
        return self.policy.act(obs, target_xy)
