"""Robots the deployment loop can drive: a small protocol and two implementations.

``Robot``: ``read_joints() -> (7,)`` rad, ``command_joints(q)`` (joint position targets,
rad), ``stop()`` (hold still now), ``close()``. Errors are ``RobotError`` with a one-line
message.

* ``SimFranka``: the pushjax scene on C MuJoCo (an object on the table), stepping physics
  for one control tick (50 ms) per ``command_joints`` call, each target reached through the
  same joint motion generator as in training (``pushjax.servo``), with a configurable command
  latency (ticks of delay) and joint-reading noise. Stands in for the real robot in tests
  and in the simulated proof (``bench/bench_deploy.py``).
* ``FrankaRobot``: an adapter for a real Franka Panda through ``franky``
  (``pip install pushjax[franka]``, which installs ``franky-control``). NOT TESTED AGAINST
  HARDWARE: written against franky's documented API (``Robot(ip)``,
  ``current_joint_state.position``, ``JointWaypointMotion``, ``move(..., asynchronous=True)``).
"""
from __future__ import annotations

import collections
import copy
from typing import Protocol, runtime_checkable

import mujoco
import numpy as np

from pushjax.errors import PushjaxError
from pushjax import randomization, servo
from pushjax.geometry import yaw_of
from pushjax.config import EnvConfig
from pushjax.task_model import TaskModel
from pushjax.scene import Scene


class RobotError(PushjaxError, RuntimeError):
    """The robot cannot be reached or refused a command; the message says which."""


@runtime_checkable
class Robot(Protocol):
    def read_joints(self) -> np.ndarray:
        """Measured joint positions (7,), rad."""

    def command_joints(self, q: np.ndarray) -> None:
        """Send joint position targets (7,), rad."""

    def stop(self) -> None:
        """Stop moving now and hold the current position."""

    def close(self) -> None:
        """Release the connection (the robot is stopped first)."""


def _check_cmd(q) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64).reshape(-1)
    if q.shape != (7,) or not np.all(np.isfinite(q)):
        raise RobotError(f"joint command must be 7 finite values, got {q}")
    return q


class SimFranka:
    """A simulated Panda on C MuJoCo, one 50 ms control tick per command.

    Args:
        scene: a compiled scene (e.g. ``pushjax.real.sim_scene.build_tagged_scene(...).scene``);
            default: ``pushjax.scene.build_scene(env_cfg.object_name)``.
        env_cfg: task and randomization settings (episode draws as in simulation).
        latency_ticks: a command takes effect this many ticks after it is sent.
        joint_noise_std: std (rad) of Gaussian noise added to every joint reading.
        seed: seed of the reading noise.
    """

    def __init__(self, scene: Scene | None = None, env_cfg: EnvConfig = EnvConfig(), *, latency_ticks: int = 0,
                 joint_noise_std: float = 0.0, seed: int = 0, core: TaskModel | None = None):
        if latency_ticks < 0:
            raise RobotError(f"latency_ticks must be >= 0, got {latency_ticks}")
        if joint_noise_std < 0:
            raise RobotError(f"joint_noise_std must be >= 0, got {joint_noise_std}")
        self.env_cfg = env_cfg
        self.core = core or TaskModel(env_cfg, scene)
        self.model = copy.deepcopy(self.core.scene.model)
        self.data = mujoco.MjData(self.model)
        self.ids = self.core.ids
        self.latency_ticks = int(latency_ticks)
        self.joint_noise_std = float(joint_noise_std)
        self._rng = np.random.default_rng(seed)
        self._nominal = randomization.ObjectPhysicsFields(
            *(np.array(a) for a in randomization.nominal_fields(self.core.scene.model)))
        self._queue: collections.deque = collections.deque()
        self.ticks = 0
        self.stopped = False
        self.closed = False
        self.params = None
        self.reset_to(self.core.q_home)

    # -- setup -----------------------------------------------------------------------------
    def reset_to(self, q_arm, object_xy=None, object_yaw: float = 0.0, target_xy=None,
                 mass: float | None = None, friction: float | None = None) -> None:
        """Put the arm at ``q_arm`` (at rest, holding it) and the object upright at ``object_xy``."""
        m, d, ids = self.model, self.data, self.ids
        mass = float(ids.nominal_mass) if mass is None else float(mass)
        friction = self.core.nominal_friction if friction is None else float(friction)
        f = randomization.object_physics(self._nominal, ids, mass, friction, np)
        for name, value in f._asdict().items():
            getattr(m, name)[:] = value
        mujoco.mj_resetData(m, d)
        q_arm = _check_cmd(q_arm)
        d.qpos[ids.arm_qpos_adr] = q_arm
        if object_xy is not None:
            a = ids.object_qpos_adr
            d.qpos[a:a + 7] = np.concatenate([np.asarray(object_xy, float), [self.core.rest_height],
                                              randomization.yaw_quat(float(object_yaw), np)])
        if target_xy is not None:
            d.mocap_pos[ids.target_mocap] = [*np.asarray(target_xy, float), 0.0]
        d.ctrl[ids.arm_ctrl] = q_arm
        self._servo = servo.at_rest(q_arm, np)
        self._target = q_arm.copy()
        mujoco.mj_forward(m, d)
        self._queue = collections.deque([q_arm.copy()] * self.latency_ticks)
        self.ticks = 0
        self.stopped = False

    def reset_episode(self, key) -> randomization.EpisodeParams:
        """Draw an episode as the simulation does (``TaskModel.episode``) and reset to it."""
        import jax
        p = jax.tree.map(np.asarray, self.core.episode(key))
        q = np.asarray(self.core.start_q(p.pusher_xy))  # one compiled IK program (PandaKinematics.solve)
        self.reset_to(q, p.object_xy, float(p.object_yaw), p.target_xy, float(p.mass), float(p.friction))
        self.params = p
        return p

    # -- Robot protocol --------------------------------------------------------------------
    def read_joints(self) -> np.ndarray:
        if self.closed:
            raise RobotError("simulated robot is closed")
        q = self.data.qpos[self.ids.arm_qpos_adr].copy()
        if self.joint_noise_std:
            q += self._rng.normal(0.0, self.joint_noise_std, 7)
        return q

    def command_joints(self, q) -> None:
        """Queue a joint target and advance the simulation by one control tick."""
        if self.closed:
            raise RobotError("simulated robot is closed")
        q = _check_cmd(q)
        self.stopped = False
        self._queue.append(q.copy())
        self._apply(self._queue.popleft())
        self.step_tick()

    def step_tick(self) -> None:
        """Advance physics by one control tick toward the current targets."""
        for _ in range(self.core.substeps):
            self._servo, self.data.ctrl[self.ids.arm_ctrl] = self.core.servo_substep(self._servo, self._target, np)
            mujoco.mj_step(self.model, self.data)
        self.ticks += 1
        if not np.all(np.isfinite(self.data.qpos)):
            raise RobotError("simulation became unstable (non-finite state)")

    @property
    def joint_target(self) -> np.ndarray:
        """The joint target (7,) rad the motion generator is moving toward now (after latency)."""
        return self._target.copy()

    def _apply(self, q) -> None:
        lo, hi = self.model.actuator_ctrlrange[self.ids.arm_ctrl].T
        self._target = np.clip(q, lo, hi)

    def stop(self) -> None:
        """Hold the current measured position; pending (delayed) commands are dropped."""
        q = self.data.qpos[self.ids.arm_qpos_adr].copy()
        self._queue = collections.deque([q.copy()] * self.latency_ticks)
        self._apply(q)
        self._servo = servo.at_rest(self._target, np)
        self.data.ctrl[self.ids.arm_ctrl] = self._target
        self.stopped = True

    def close(self) -> None:
        if not self.closed:
            self.stop()
            self.closed = True

    # -- ground truth (tests, benchmark, simulated camera) ------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    def object_xy(self) -> np.ndarray:
        """True object CoM xy (m): for scoring and the ground-truth pose source only."""
        return self.data.xipos[self.ids.object_body, :2].copy()

    def object_yaw(self) -> float:
        return float(yaw_of(self.data.xmat[self.ids.object_body].reshape(3, 3), np))

class FrankaRobot:
    """A real Franka Panda through ``franky`` (joint position targets, asynchronous motions).

    NOT TESTED AGAINST HARDWARE. ``franky`` (pip package ``franky-control``) is imported
    here, not at module import, so the rest of pushjax works without it.

    Args:
        ip: the robot's FCI IP address.
        relative_dynamics_factor: franky's velocity/acceleration/jerk scale (0, 1]. The deploy
            CLI passes ``--velocity-scale``, the controller's joint velocity cap, so that both
            limit the arm alike; below 1 the arm moves less per tick than the policy trained with.
    """

    def __init__(self, ip: str, relative_dynamics_factor: float = 1.0):
        if not 0 < relative_dynamics_factor <= 1:
            raise RobotError(f"relative_dynamics_factor must be in (0, 1], got {relative_dynamics_factor}")
        try:
            import franky  # noqa: F401
        except ImportError:
            raise RobotError("the Franka backend needs the franky library: pip install pushjax[franka] "
                             "(or pip install franky-control)") from None
        self._franky = franky
        self.ip = ip
        try:
            self._robot = franky.Robot(ip)
            self._robot.recover_from_errors()
            self._robot.relative_dynamics_factor = float(relative_dynamics_factor)
        except Exception as exc:
            raise RobotError(f"cannot connect to the Franka at {ip}: {type(exc).__name__}: {exc}") from None
        self.closed = False

    def read_joints(self) -> np.ndarray:
        try:
            return np.asarray(self._robot.current_joint_state.position, dtype=np.float64).reshape(7)
        except Exception as exc:
            raise RobotError(f"Franka at {self.ip} did not answer a joint-state read: {exc}") from None

    def command_joints(self, q) -> None:
        q = _check_cmd(q)
        f = self._franky
        try:
            motion = f.JointWaypointMotion([f.JointWaypoint(q.tolist())])
            self._robot.move(motion, asynchronous=True)
        except Exception as exc:
            raise RobotError(f"Franka at {self.ip} rejected a joint command: {exc}") from None

    def stop(self) -> None:
        """Replace the running motion by one to the current position (a controlled halt)."""
        try:
            if hasattr(self._robot, "stop"):
                self._robot.stop()
            else:
                q = self.read_joints()
                f = self._franky
                self._robot.move(f.JointWaypointMotion([f.JointWaypoint(q.tolist())]), asynchronous=True)
            if hasattr(self._robot, "join_motion"):
                self._robot.join_motion()
        except Exception as exc:
            raise RobotError(f"Franka at {self.ip}: stop failed ({exc}); use the emergency stop") from None

    def close(self) -> None:
        if not self.closed:
            try:
                self.stop()
            finally:
                self.closed = True
