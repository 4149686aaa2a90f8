"""The same pushing task on C MuJoCo (``mujoco.MjData``), for CPU evaluation and as the
real-robot stand-in.

It shares everything with the MJX environment through ``pushjax.task_model`` (``TaskModel``
and the end-of-step function ``end_of_step``) and ``pushjax.task``: the scene, the per-episode draws (``randomization.draw_episode`` with the
same key gives the same episode), the JAX IK (jitted once, called per control step), the
observation and the reward terms (numpy versions of the same functions).
"""
from __future__ import annotations

import copy
from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from pushjax import contact, randomization, servo, task
from pushjax.config import ConfigError, EnvConfig
from pushjax.task_model import TaskModel, end_of_step


class StepInfo(NamedTuple):
    reward: float
    terms: dict
    theta: float
    d3: float
    contact: bool
    d2: float
    success: bool
    failure: bool
    nonfinite: bool
    toppled: bool = False  # the object lies on a side face (pushjax.task.toppled)


class MujocoPushEnv:
    """One environment on C MuJoCo. ``reset(key)`` -> obs; ``step(action)`` -> (obs, done, info)."""

    def __init__(self, cfg: EnvConfig = EnvConfig(), core: TaskModel | None = None):
        self.cfg = cfg
        self.core = core or TaskModel(cfg)
        if self.core.slots > 1:
            raise ConfigError("a family scene (--object-family) trains on MJX only; evaluate on C MuJoCo "
                              "with single objects (eval.py --object-xml FILE ...)")
        self.model = copy.deepcopy(self.core.scene.model)  # private: mass/friction are rewritten
        self.data = mujoco.MjData(self.model)
        self._nominal_fields = randomization.ObjectPhysicsFields(
            *(np.array(a) for a in randomization.nominal_fields(self.core.scene.model)))
        self._sensor_adr = tuple(int(a) for a in self.core.ids.contact_sensor_adr)
        self._episode = jax.jit(self.core.episode)
        self._start_q = jax.jit(self.core.start_q)
        self._ik = jax.jit(self.core.joint_targets)
        self.params: randomization.EpisodeParams | None = None
        self._servo: servo.ServoReference | None = None
        self._last_view: task.TaskView | None = None
        self.steps = 0

    @property
    def nominal_friction(self) -> float:
        return self.core.nominal_friction

    def _apply_physics(self, mass: float, friction: float) -> None:
        f = randomization.object_physics(self._nominal_fields, self.core.ids, mass, friction, np)
        for name, value in f._asdict().items():
            getattr(self.model, name)[:] = value


    def view(self, reading: contact.ContactReading | None = None) -> task.TaskView:
        """The task's view of the current state; ``reading`` defaults to the last substep's."""
        if reading is None:
            reading = contact.decode(self.data.sensordata, self._sensor_adr, np)
        return task.view_from_data(self.data, self.core.ids, np.asarray(self.params.target_xy),
                                   self.cfg.task, reading, np)

    def reset(self, key: jax.Array) -> np.ndarray:
        params = jax.tree.map(np.asarray, self._episode(key))
        self.params = params
        self._apply_physics(float(params.mass), float(params.friction))
        q_arm = np.asarray(self._start_q(jnp.asarray(params.pusher_xy)))
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.core.initial_qpos(params, q_arm, np)
        self.data.ctrl[self.core.ids.arm_ctrl] = q_arm
        self._servo = servo.at_rest(q_arm, np)
        self.data.mocap_pos[self.core.ids.target_mocap] = [*params.target_xy, 0.0]
        mujoco.mj_forward(self.model, self.data)
        self.steps = 0
        self._last_view = self.view()
        return task.observe(self._last_view, self.cfg.task, np)

    def step(self, action) -> tuple[np.ndarray, bool, StepInfo]:
        prev = self._last_view
        ee = task.ee_target(prev, np.asarray(action, np.float64), self.cfg.task, np)
        q_now = self.data.qpos[self.core.ids.arm_qpos_adr]
        # numpy straight into the jitted IK: a jnp.asarray per argument costs ~0.3 ms here.
        q_cmd = np.asarray(self._ik(q_now.astype(np.float32), ee.astype(np.float32)))
        q_cmd = q_cmd.astype(np.float64)
        acc = contact.empty_sum(np)
        for _ in range(self.core.substeps):  # contact read over the whole step (pushjax.contact)
            self._servo, self.data.ctrl[self.core.ids.arm_ctrl] = self.core.servo_substep(self._servo, q_cmd, np)
            mujoco.mj_step(self.model, self.data)
            acc = contact.add(acc, contact.decode(self.data.sensordata, self._sensor_adr, np))
        self.steps += 1
        view = self._last_view = self.view(contact.step_mean(acc, np))
        res = task.evaluate_step(view, prev, self.cfg.task, np)
        obs = task.observe(view, self.cfg.task, np)
        end = end_of_step(res, obs, self.data.qpos, self.data.qvel, np)
        done = bool(end.terminal) or self.steps >= self.cfg.task.max_steps
        g = res.geometry
        info = StepInfo(reward=float(end.reward), terms={k: float(v) for k, v in res.terms.items()},
                        theta=float(g.theta), d3=float(g.d3), contact=bool(g.in_contact),
                        d2=float(res.outcome.d2), success=bool(end.success), failure=bool(end.failure),
                        nonfinite=bool(end.nonfinite), toppled=bool(task.toppled(view)))
        obs = end.obs
        return obs, done, info
