"""The pushing task as a Gymnasium environment, on C MuJoCo (``pushjax.mujoco_env``).

    import gymnasium
    import pushjax.gym_env  # registers the ids below
    env = gymnasium.make("pushjax/PandaPushContact-v0")             # paper Eq. 6 reward
    env = gymnasium.make("pushjax/PandaPushBaseline-v0")            # paper Eq. 7 reward
    env = gymnasium.make("pushjax/PandaPushContact-v0", object_name="triangle", randomize_target=True)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

(``gymnasium.make("pushjax.gym_env:pushjax/PandaPushContact-v0")`` imports the module itself.)
Needs the ``gym`` extra: ``pip install -e '.[gym]'``.

Observation (float32, paper Eq. 4, base frame): ``[d1, d2, theta, px, py, ex, ey]`` in m and
rad (``pushjax.config.TaskConfig``), with ``[tx, ty]`` (m) appended when ``randomize_target``
and then ``[cos psi, sin psi]`` of the object's yaw when ``observe_object_yaw``, then the shape
descriptor with ``observe_object_shape`` (``pushjax.footprint``).
Action: ``[dx, dy, dtheta]`` in [-1, 1]^3, scaled to at most 2 cm and 0.1 rad per 50 ms step.
One step is one 20 Hz control step: IK, then the physics substeps of 50 ms.

Episodes: ``terminated`` when the object is within 2 cm of the target (success), leaves the
workspace (failure) or the physics diverges (non-finite state); ``truncated`` at ``max_steps``
(default 100 = 5 s) otherwise. ``info`` holds the step's details (``success``, ``failure``,
``d2``, reward ``terms``, ...; ``is_success`` as Stable-Baselines3 reads it).

Seeding: after ``reset(seed=s)`` the k-th episode (k = 0, 1, ...) is drawn from the key
``split(fold_in(PRNGKey(s), k))[1]``, the key ``eval.py --seed s`` gives its episode k, so the
two play the same episodes. A first ``reset()`` without a seed takes one from ``np_random``.

Rendering: only ``render_mode=None`` (no rendering); ``eval.py --video`` renders episodes.
"""
from __future__ import annotations

import dataclasses

import gymnasium
import jax
import numpy as np
from gymnasium import spaces

from pushjax.config import TRAINING_OBJECT, EnvConfig, TaskConfig
from pushjax.mujoco_env import MujocoPushEnv, StepInfo

ENV_IDS = {"pushjax/PandaPushContact-v0": "contact", "pushjax/PandaPushBaseline-v0": "baseline"}
_SEED_LIMIT = 2**32  # reset seeds: 0 <= seed < 2**32 (a 32-bit PRNGKey seed)


class ResetNeeded(RuntimeError):
    """step() before the first reset() or after the episode ended."""


def episode_key(seed: int, episode: int) -> jax.Array:
    """The C MuJoCo reset key of episode ``episode`` after seeding with ``seed`` (the key
    ``pushjax.evaluation.runner.mujoco_keys`` gives that episode)."""
    k = jax.random.fold_in(jax.random.PRNGKey(seed), episode)
    return jax.random.split(k)[1]


def task_config(reward: str, randomize_target: bool, max_steps: int | None,
                observe_object_yaw: bool = False, observe_object_shape: int = 0) -> TaskConfig:
    """The TaskConfig of the constructor's options (ConfigError, one line, when invalid)."""
    task = TaskConfig()
    task = dataclasses.replace(task, reward=reward, randomize_target=bool(randomize_target),
                               observe_object_yaw=bool(observe_object_yaw),
                               observe_object_shape=int(observe_object_shape),
                               max_steps=task.max_steps if max_steps is None else int(max_steps))
    return task.validate()


class PandaPushEnv(gymnasium.Env):
    """Push the object to the target with the Panda's fingertips (one C MuJoCo world).

    Options: ``reward`` "contact" (paper Eq. 6) or "baseline" (Eq. 7); ``object_name`` a
    built-in object (block, triangle, circle, hexagon, square) or the path of an object .xml;
    ``randomize_target`` draws the target per episode and appends it to the observation;
    ``observe_object_yaw`` appends [cos, sin] of the object's yaw; ``observe_object_shape = K``
    the object's shape descriptor (K support distances, m; ``pushjax.footprint``);
    ``max_steps`` the step limit per episode (default 100 = 5 s at 20 Hz).
    """

    metadata = {"render_modes": [], "render_fps": 20}

    def __init__(self, reward: str = "contact", object_name: str = TRAINING_OBJECT,
                 randomize_target: bool = False, max_steps: int | None = None, render_mode: str | None = None,
                 observe_object_yaw: bool = False, observe_object_shape: int = 0):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported: PandaPushEnv renders nothing "
                             "(use render_mode=None; eval.py --video renders episodes)")
        self.render_mode = None
        task = task_config(reward, randomize_target, max_steps, observe_object_yaw, observe_object_shape)
        self.sim = MujocoPushEnv(EnvConfig(object_name=str(object_name), task=task))
        self.task = task
        n = task.observation_size
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(task.action_size,), dtype=np.float32)
        self._seed: int | None = None
        self._episode = 0        # episodes reset since the last seed
        self._running = False    # an episode is under way (step() allowed)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns (observation, info). ``options`` takes no keys."""
        if options:
            raise ValueError(f"PandaPushEnv.reset takes no options, got {sorted(options)}")
        if seed is not None and not 0 <= int(seed) < _SEED_LIMIT:
            raise ValueError(f"seed must be in [0, 2**32), got {seed}")
        super().reset(seed=seed)
        if seed is not None:
            self._seed, self._episode = int(seed), 0
        elif self._seed is None:
            self._seed, self._episode = int(self.np_random.integers(_SEED_LIMIT)), 0
        obs = self.sim.reset(episode_key(self._seed, self._episode))
        self._episode += 1
        self._running = True
        return obs.astype(np.float32), self._reset_info()

    def _reset_info(self) -> dict:
        """The episode's draws: object mass (kg), friction, start pose and target (m, rad)."""
        p = self.sim.params
        return {"mass_kg": float(p.mass), "friction": float(p.friction),
                "object_xy": np.asarray(p.object_xy, np.float64).copy(), "object_yaw": float(p.object_yaw),
                "target_xy": np.asarray(p.target_xy, np.float64).copy(),
                "pusher_xy": np.asarray(p.pusher_xy, np.float64).copy()}

    def step(self, action):
        """One 50 ms control step; returns (obs, reward, terminated, truncated, info)."""
        if not self._running:
            raise ResetNeeded("call reset() before step() (no episode under way, or the last one ended)")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        obs, _, info = self.sim.step(a)
        terminated = bool(info.success or info.failure or info.nonfinite)
        truncated = not terminated and self.sim.steps >= self.task.max_steps
        self._running = not (terminated or truncated)
        return obs.astype(np.float32), float(info.reward), terminated, truncated, step_info(info, self.sim.steps)


def step_info(info: StepInfo, steps: int) -> dict:
    """A step's ``info``: the fields of ``MujocoPushEnv``'s StepInfo, ``steps`` taken so far
    and ``is_success``."""
    d = info._asdict()
    d["terms"] = dict(info.terms)
    d["steps"] = int(steps)
    d["is_success"] = bool(info.success)
    return d


def register_envs() -> None:
    """Register the ids of ENV_IDS with Gymnasium (again: nothing happens)."""
    for env_id, reward in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point="pushjax.gym_env:PandaPushEnv", kwargs={"reward": reward})


register_envs()
