"""Cartesian control of a Panda with mink: a policy action -> joint position targets.

The policy's action ``[dx, dy, dtheta]`` in [-1, 1]^3 is turned into an end-effector
target exactly as in simulation (``pushjax.task.ee_target``: the same scaling, workspace
clip and yaw limit), the target pose is the pusher site at ``task.pusher_height_m`` pointing
straight down with yaw ``neutral_yaw + theta`` (``R = Rz(yaw) @ Rx(pi)``, as
``pushjax.ik.down_rotation``), and mink solves a small QP per sub-step:

* ``FrameTask`` on the site ``pusher`` (full 6-D pose: height, roll and pitch are held),
* ``PostureTask`` toward a home posture (the redundant elbow),
* ``ConfigurationLimit`` (joint position limits) and ``VelocityLimit`` (per-joint speed cap:
  Franka's 2.175 rad/s for joints 1-4 and 2.61 rad/s for joints 5-7, times
  ``velocity_scale``), solver ``daqp``.

One control tick (``dt``, 50 ms) is split into ``iterations`` sub-steps of ``dt/iterations``
each, so the commanded joint change over a tick is at most ``v_max * dt`` (also clipped
explicitly afterwards). A target that cannot be reached (outside the arm's reach, or
blocked by joint limits) raises ``ControllerError``; the caller must then stop the robot.

The mink model is built from the arm alone: any MJCF whose joints are named
``joint1``..``joint7`` and that has a site ``pusher``; every other joint (objects' free
joints, fingers), actuator, tendon, equality and keyframe is removed before compiling.
Units: metres, radians, seconds.
"""
from __future__ import annotations

import math
import os
import pathlib
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from pushjax import task as task_lib
from pushjax.config import MJCF_DIR, TaskConfig
from pushjax.contact import no_contact
from pushjax.scene import ARM_JOINTS, PUSHER_SITE

PANDA_XML = MJCF_DIR / "panda.xml"
# Franka Emika Panda joint velocity limits, rad/s (datasheet).
FRANKA_MAX_JOINT_VEL = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
READY_Q = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])


class ControllerError(RuntimeError):
    """The controller cannot produce a safe command (unreachable target, bad model...)."""


def down_rotation_np(yaw: float) -> np.ndarray:
    """``Rz(yaw) @ Rx(pi)``: a frame pointing straight down with the given world yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


# --- arm-only model --------------------------------------------------------------------

def _prune_to_arm(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    names = [j.name for j in spec.joints]
    missing = [n for n in ARM_JOINTS if n not in names]
    if missing:
        raise ControllerError(f"the MJCF has no joints {missing}: a Panda needs joint1..joint7")
    if spec.site(PUSHER_SITE) is None:
        raise ControllerError(f"the MJCF has no site '{PUSHER_SITE}' (the pusher TCP)")
    for kind in ("keys", "actuators", "tendons", "equalities", "sensors", "excludes", "pairs"):
        for el in list(getattr(spec, kind)):
            spec.delete(el)
    for j in list(spec.joints):
        if j.name not in ARM_JOINTS:
            spec.delete(j)
    return spec


def load_arm_model(mjcf: str | os.PathLike | mujoco.MjSpec | None = None) -> mujoco.MjModel:
    """Compile an arm-only MjModel (7 hinge joints) from a Panda MJCF path or MjSpec.

    ``None`` loads ``mjcf/panda.xml``. A file that leaves ``<compiler angle>`` at MJCF's
    default (degrees) but writes the Panda's joint ranges in radians (as
    ``mjcf/panda.xml``, which is meant to be included by the radian arena) is detected from
    joint1's range (< 0.5 rad after compiling in degrees) and recompiled in radians.
    """
    path = PANDA_XML if mjcf is None else mjcf
    if isinstance(path, mujoco.MjSpec):
        spec = path.copy() if hasattr(path, "copy") else path
    else:
        path = pathlib.Path(path)
        if not path.is_file():
            raise ControllerError(f"robot MJCF {path} does not exist")
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except Exception as exc:
            raise ControllerError(f"robot MJCF {path} does not parse: {str(exc).strip().splitlines()[0]}") from None
    spec = _prune_to_arm(spec)
    try:
        model = spec.compile()
        if spec.compiler.degree and np.max(np.abs(model.jnt_range[model.joint("joint1").id])) < 0.5:
            spec.compiler.degree = False
            model = spec.compile()
    except ControllerError:
        raise
    except Exception as exc:
        raise ControllerError(f"robot MJCF does not compile as an arm: {str(exc).strip().splitlines()[0]}") from None
    if model.nq != 7 or model.nv != 7:
        raise ControllerError(f"arm model has nq={model.nq}, nv={model.nv}; expected 7 hinge joints")
    return model


# --- controller ------------------------------------------------------------------------

@dataclass(frozen=True)
class ControllerConfig:
    dt: float = 0.05                                  # s per control tick (20 Hz)
    max_joint_vel: tuple[float, ...] = FRANKA_MAX_JOINT_VEL  # rad/s, joints 1..7
    velocity_scale: float = 1.0                       # cap = scale * max_joint_vel
    iterations: int = 4                               # QP sub-steps per tick
    # Costs per axis: position (x, y, z) in the world, orientation (roll, pitch, yaw) in the
    # pusher frame. Height, roll and pitch weigh 20x more, so that when the joint velocity
    # cap binds the QP gives up progress in x, y and yaw, not the height or the tilt.
    position_cost: tuple[float, float, float] = (1.0, 1.0, 20.0)
    orientation_cost: tuple[float, float, float] = (20.0, 20.0, 1.0)
    posture_cost: float = 1e-3
    lm_damping: float = 1e-6
    damping: float = 1e-4
    solver: str = "daqp"
    limit_margin_rad: float = 0.0                     # keep this far from joint limits
    reach_tolerance_m: float = 0.003                  # converged-solve error that means "unreachable"
    reach_tolerance_rad: float = 0.03

    def validate(self) -> "ControllerConfig":
        if len(self.max_joint_vel) != 7 or min(self.max_joint_vel) <= 0:
            raise ControllerError(f"max_joint_vel needs 7 positive values, got {self.max_joint_vel}")
        if not 0 < self.velocity_scale <= 1.0:
            raise ControllerError(f"velocity_scale must be in (0, 1], got {self.velocity_scale}")
        if self.dt <= 0 or self.iterations < 1:
            raise ControllerError("dt must be > 0 and iterations >= 1")
        return self


class CartesianController:
    """mink IK for the pusher: ``command(q_measured, action) -> (q_target, ee_target)``.

    Args:
        mjcf: a Panda MJCF path or MjSpec (joints joint1..joint7, site ``pusher``);
            None: ``mjcf/panda.xml``.
        task: the task settings (action scaling, workspace, pusher height, neutral yaw).
        config: solver settings and the joint velocity cap.
        q_home: posture target (7,); default: the ready pose.
    """

    def __init__(self, mjcf=None, task: TaskConfig = TaskConfig(), config: ControllerConfig = ControllerConfig(),
                 q_home=None):
        self.task = task
        self.config = config.validate()
        self.model = load_arm_model(mjcf)
        m = self.model
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in ARM_JOINTS])
        self._site = m.site(PUSHER_SITE).id
        self.q_lower = np.array([m.jnt_range[m.joint(n).id, 0] for n in ARM_JOINTS]) + config.limit_margin_rad
        self.q_upper = np.array([m.jnt_range[m.joint(n).id, 1] for n in ARM_JOINTS]) - config.limit_margin_rad
        self.v_max = np.asarray(config.max_joint_vel, float) * config.velocity_scale
        self.configuration = mink.Configuration(m)
        self.ee_task = mink.FrameTask(PUSHER_SITE, "site", position_cost=config.position_cost,
                                      orientation_cost=config.orientation_cost, lm_damping=config.lm_damping)
        self.posture = mink.PostureTask(m, cost=config.posture_cost)
        self.limits = [
            mink.ConfigurationLimit(m, min_distance_from_limits=config.limit_margin_rad),
            mink.VelocityLimit(m, {n: float(v) for n, v in zip(ARM_JOINTS, self.v_max)}),
        ]
        self.set_home(READY_Q if q_home is None else q_home)

    # -- helpers ---------------------------------------------------------------------------
    def _full_q(self, q_arm) -> np.ndarray:
        q = self.model.qpos0.copy()
        q[self._qadr] = q_arm
        return q

    def _check_q(self, q, what="joint positions") -> np.ndarray:
        q = np.asarray(q, dtype=np.float64).reshape(-1)
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise ControllerError(f"{what} must be 7 finite values, got {q}")
        return q

    def set_home(self, q_home) -> None:
        self.q_home = np.clip(self._check_q(q_home, "q_home"), self.q_lower, self.q_upper)
        self.posture.set_target(self._full_q(self.q_home))

    def fk(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Pusher site position (3,) and rotation (3, 3) in the base frame."""
        self.configuration.update(self._full_q(self._check_q(q)))
        d = self.configuration.data
        return d.site_xpos[self._site].copy(), d.site_xmat[self._site].reshape(3, 3).copy()

    def T_base_ee(self, q) -> np.ndarray:
        p, R = self.fk(q)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        return T

    def view(self, q, object_xy, target_xy) -> task_lib.TaskView:
        """The task's view with the pusher from FK of ``q`` (no contact sensing)."""
        p, R = self.fk(q)
        return task_lib.TaskView(pusher_xy=p[:2], pusher_yaw=task_lib.yaw_from_xmat(R, np) - self.task.neutral_yaw_rad,
                                 object_xy=np.asarray(object_xy, float), target_xy=np.asarray(target_xy, float),
                                 contact=no_contact(np))

    def target_pose(self, ee_target) -> tuple[np.ndarray, np.ndarray]:
        """``(x, y, theta)`` -> (position (3,), rotation (3, 3)) of the pusher site."""
        x, y, theta = (float(v) for v in ee_target)
        return (np.array([x, y, self.task.pusher_height_m]),
                down_rotation_np(theta + self.task.neutral_yaw_rad))

    @staticmethod
    def pose_error(p, R, target_p, target_R) -> tuple[float, float]:
        """(position error m, rotation error rad)."""
        c = (np.trace(target_R @ R.T) - 1.0) / 2.0
        return float(np.linalg.norm(p - target_p)), float(math.acos(min(1.0, max(-1.0, c))))

    def _iterate(self, q0, target_p, target_R, n: int, dt: float, velocity_limited: bool) -> np.ndarray:
        self.ee_task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(target_R), target_p))
        cfg = self.configuration
        cfg.update(self._full_q(np.clip(q0, self.q_lower, self.q_upper)))
        limits = self.limits if velocity_limited else self.limits[:1]
        for _ in range(n):
            try:
                v = mink.solve_ik(cfg, [self.ee_task, self.posture], dt, self.config.solver,
                                  damping=self.config.damping, limits=limits)
            except mink.NoSolutionFound as exc:
                raise ControllerError(f"IK found no solution within the joint limits ({exc})") from None
            cfg.integrate_inplace(v, dt)
        return cfg.q[self._qadr].copy()

    # -- public API ------------------------------------------------------------------------
    def solve(self, q0, target_p, target_R, iterations: int = 200, tol_m: float = 1e-5) -> np.ndarray:
        """Converged IK (no velocity cap; joint limits respected): joint positions (7,)."""
        q = self._check_q(q0, "start configuration")
        target_p, target_R = np.asarray(target_p, float), np.asarray(target_R, float)
        for _ in range(max(1, iterations // 10)):
            q = self._iterate(q, target_p, target_R, 10, 0.1, velocity_limited=False)
            p, R = self.fk(q)
            e_p, e_r = self.pose_error(p, R, target_p, target_R)
            if e_p < tol_m and e_r < 10 * tol_m:
                break
        return q

    def reachable(self, q0, target_p, target_R) -> tuple[bool, float, float]:
        q = self.solve(q0, target_p, target_R)
        p, R = self.fk(q)
        e_p, e_r = self.pose_error(p, R, target_p, target_R)
        return (e_p <= self.config.reach_tolerance_m and e_r <= self.config.reach_tolerance_rad), e_p, e_r

    def step_to_pose(self, q_measured, target_p, target_R) -> np.ndarray:
        """Joint targets for one tick toward a pose: within joint limits, and at most
        ``v_max * dt`` from ``q_measured``. Raises ControllerError if the pose cannot be reached."""
        q0 = self._check_q(q_measured, "measured joint positions")
        target_p, target_R = np.asarray(target_p, float), np.asarray(target_R, float)
        c = self.config
        q = self._iterate(q0, target_p, target_R, c.iterations, c.dt / c.iterations, velocity_limited=True)
        step = np.clip(q - q0, -self.v_max * c.dt, self.v_max * c.dt)
        q = np.clip(q0 + step, self.q_lower, self.q_upper)
        p, R = self.fk(q)
        e_p, e_r = self.pose_error(p, R, target_p, target_R)
        if e_p > c.reach_tolerance_m or e_r > c.reach_tolerance_rad:
            ok, e_p, e_r = self.reachable(q0, target_p, target_R)
            if not ok:
                raise ControllerError(
                    f"end-effector target ({target_p[0]:.3f}, {target_p[1]:.3f}, {target_p[2]:.3f}) m is unreachable: "
                    f"best IK pose is {e_p * 1000:.1f} mm / {math.degrees(e_r):.1f} deg off")
        return q

    def command(self, q_measured, action, object_xy=(0.0, 0.0), target_xy=(0.0, 0.0)):
        """Policy action -> (joint targets (7,), ee target ``(x, y, theta)``), as in simulation."""
        view = self.view(q_measured, object_xy, target_xy)
        ee = task_lib.ee_target(view, np.asarray(action, np.float64), self.task, np)
        p, R = self.target_pose(ee)
        return self.step_to_pose(q_measured, p, R), ee

    def plan_to_pose(self, q0, target_p, target_R, max_ticks: int = 200, tol_m: float = 5e-4,
                     tol_rad: float = 5e-3) -> list[np.ndarray]:
        """Velocity-limited joint waypoints (one per tick) from ``q0`` to a pose.

        Raises ControllerError if the pose is unreachable or not reached in ``max_ticks``."""
        target_p, target_R = np.asarray(target_p, float), np.asarray(target_R, float)
        ok, e_p, e_r = self.reachable(q0, target_p, target_R)
        if not ok:
            raise ControllerError(f"pose at ({target_p[0]:.3f}, {target_p[1]:.3f}, {target_p[2]:.3f}) m is unreachable: "
                                  f"best IK pose is {e_p * 1000:.1f} mm / {math.degrees(e_r):.1f} deg off")
        q = self._check_q(q0)
        c = self.config
        out = []
        for _ in range(max_ticks):
            q_new = self._iterate(q, target_p, target_R, c.iterations, c.dt / c.iterations, velocity_limited=True)
            q_new = np.clip(q + np.clip(q_new - q, -self.v_max * c.dt, self.v_max * c.dt), self.q_lower, self.q_upper)
            out.append(q_new)
            q = q_new
            p, R = self.fk(q)
            e_p, e_r = self.pose_error(p, R, target_p, target_R)
            if e_p < tol_m and e_r < tol_rad:
                return out
        raise ControllerError(f"pose not reached within {max_ticks} ticks ({e_p * 1000:.1f} mm, {math.degrees(e_r):.2f} deg off)")
