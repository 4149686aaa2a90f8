"""Cartesian control of a Panda with mink: a policy action -> joint position targets.

The policy's action ``[dx, dy, dtheta]`` in [-1, 1]^3 is turned into an end-effector
target exactly as in simulation (``pushjax.task.ee_target``: the same scaling, workspace
clip and yaw limit), the target pose is the pusher site at ``task.pusher_height_m`` pointing
straight down with yaw ``neutral_yaw + theta`` (``R = Rz(yaw) @ Rx(pi)``, as
``pushjax.geometry.down_rotation``), and mink solves a small QP per sub-step (``step_to_pose``):

* ``FrameTask`` on the site ``pusher`` (full 6-D pose: height, roll and pitch are held),
* ``PostureTask`` toward a home posture (the redundant elbow),
* ``ConfigurationLimit`` (joint position limits) and ``VelocityLimit`` (per-joint speed cap:
  Franka's 2.175 rad/s for joints 1-4 and 2.61 rad/s for joints 5-7, times
  ``velocity_scale``), solver ``daqp``.

One control tick (``dt``, 50 ms) is split into ``iterations`` sub-steps of ``dt/iterations``
each, so the commanded joint change over a tick is at most ``v_max * dt`` (also clipped
explicitly afterwards). A target that cannot be reached (outside the arm's reach, or
blocked by joint limits) raises ``ControllerError``; the caller must then stop the robot.

Reachability (``reachable``; ``step_to_pose`` asks whenever its step ends off the target,
e.g. when the velocity cap binds on a large jump) is a converged IK solve from the measured
joints and, if that fails, from the home posture: a target reachable from the home posture is
never reported unreachable because the arm stands in an awkward posture. The converged
solver (``solve``) is a numpy port of the simulation's IK (``pushjax.ik``): damped least
squares on the 6-D pose error, the pull toward the home posture in the null space of the
damped pseudo-inverse, a 0.2 rad step cap per iteration, plus joint-limit clipping, a log-map
rotation error (exact up to pi) and an early exit on convergence or on a stall. One iteration
costs one MuJoCo Jacobian and a 6x6 solve (about 40 us; one mink QP costs about 250 us).

Start-up (``plan_to_pose``): a straight line in joint space, from the measured joints (at
rest) to a converged, posture-regularized IK goal on the home posture's branch
(``same_branch``), timed by one trapezoidal velocity profile within every joint's velocity
cap (``v_max``) and acceleration cap (``max_joint_acc * acceleration_scale``), one waypoint
per tick. Each joint moves monotonically, so its travel is exactly ``|q_goal - q0|``.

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
from pushjax import franka
from pushjax.errors import PushjaxError, first_line
from pushjax.geometry import down_rotation, rotation_angle, yaw_of
from pushjax.ik import dls_update
from pushjax.scene import ARM_JOINTS, PUSHER_SITE
from pushjax.servo import FRANKA_MAX_JOINT_ACC, FRANKA_MAX_JOINT_VEL  # rad/s, rad/s^2 (datasheet)

PANDA_XML = MJCF_DIR / "panda.xml"
READY_Q = np.array(franka.READY_Q)

# Converged IK (``solve``, ``reachable``): the simulation's settings (pushjax.ik.PandaKinematics.solve).
IK_DAMPING = 1e-2             # lambda of the damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1 (m, rad)
IK_POSTURE_GAIN = 0.1         # per iteration, the fraction of (q_home - q) pulled in the null space
IK_MAX_STEP_RAD = 0.2         # largest joint change per iteration, rad (pushjax.ik.MAX_STEP_RAD)
IK_STALL_WINDOW = 10          # iterations: a solve stops when its error has not fallen ...
IK_STALL_RATIO = 0.99         # ... below this fraction of its value IK_STALL_WINDOW iterations ago
IK_LEVER_M = 0.1              # m per rad: weighs the rotation error into the stall test's one number
REACH_SOLVE_ITERATIONS = 40   # per seed; reachable targets converged in <= 34 (bench_controller.py)
REACH_SOLVE_TOL_M = 1e-3      # a reachability solve stops here (a third of reach_tolerance_m) ...
REACH_SOLVE_TOL_RAD = 1e-2    # ... and here (a third of reach_tolerance_rad)
SETTLE_TOL_M = 1e-4           # posture settled: the pose within these (the pull biases it ~1e-4 m) ...
SETTLE_TOL_RAD = 1e-3
SETTLE_STEP_RAD = 1e-3        # ... and an iteration moves the joints by less than this, rad
SETTLE_ITERATIONS = 300       # most iterations of the posture-settling phase of ``solve``
GOAL_SOLVE_TOL_M = 1e-5       # the start-up goal is solved to these (then checked against the
GOAL_SOLVE_TOL_RAD = 1e-4     # plan's looser tol_m / tol_rad)

# Posture branch (``same_branch``). Over the task's workspace (x 0.35-0.65 m, y -0.25-0.35 m, the
# pusher height, yaw within +-1.5 rad) the posture-regularized solutions from the ready pose stay
# within 0.95 rad (q1), 0.28 rad (q3) and 0.64 rad (q5) of it (200 targets); the flipped posture
# the old planner reached from the ready pose had q1 = -1.8 rad, q3 = +2.4 rad.
BRANCH_Q1_TOL_RAD = 1.6       # shoulder: |q1 - q1_ref|, facing the same side of the base
BRANCH_Q3_TOL_RAD = 1.0       # upper-arm rotation (the elbow's swivel): |q3 - q3_ref|
BRANCH_Q5_TOL_RAD = 1.2       # forearm rotation (a wrist flip turns q5 by ~pi): |q5 - q5_ref|

# Start-up plan: the pusher may pass at most this far below the lower of its start and goal
# heights on the joint-space line (15 mm: the pusher's working height above the table).
PLAN_MAX_DIP_M = 0.015


class ControllerError(PushjaxError, RuntimeError):
    """The controller cannot produce a safe command (unreachable target, bad model...)."""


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
            raise ControllerError(f"robot MJCF {path} does not parse: {first_line(exc)}") from None
    spec = _prune_to_arm(spec)
    try:
        model = spec.compile()
        if spec.compiler.degree and np.max(np.abs(model.jnt_range[model.joint("joint1").id])) < 0.5:
            spec.compiler.degree = False
            model = spec.compile()
    except ControllerError:
        raise
    except Exception as exc:
        raise ControllerError(f"robot MJCF does not compile as an arm: {first_line(exc)}") from None
    if model.nq != 7 or model.nv != 7:
        raise ControllerError(f"arm model has nq={model.nq}, nv={model.nv}; expected 7 hinge joints")
    return model


# --- posture branch and joint-space motion --------------------------------------------------

def branch_violation(q, q_ref) -> str:
    """``""`` when joint positions ``q`` (7,) rad are on the posture branch of ``q_ref`` (7,) rad,
    else a one-line reason.

    Same branch: the elbow bent the same way (sign of q4) and the wrist on the same side (sign
    of q6) -- always so within the Panda's joint ranges, checked for other arms -- and the
    shoulder (q1), upper-arm (q3) and forearm (q5) rotations within ``BRANCH_Q1_TOL_RAD``,
    ``BRANCH_Q3_TOL_RAD`` and ``BRANCH_Q5_TOL_RAD`` of ``q_ref``'s.
    """
    q, q_ref = np.asarray(q, float), np.asarray(q_ref, float)
    for j, what in ((3, "elbow q4"), (5, "wrist q6")):
        if q[j] * q_ref[j] < 0:
            return f"{what} = {q[j]:+.2f} rad has the other sign than the reference's {q_ref[j]:+.2f}"
    for j, tol in ((0, BRANCH_Q1_TOL_RAD), (2, BRANCH_Q3_TOL_RAD), (4, BRANCH_Q5_TOL_RAD)):
        if abs(q[j] - q_ref[j]) > tol:
            return f"|q{j + 1} - q{j + 1}_ref| = {abs(q[j] - q_ref[j]):.2f} rad > {tol:.2f}"
    return ""


def same_branch(q, q_ref) -> bool:
    """Whether ``q`` (7,) rad is on the posture branch of ``q_ref`` (see ``branch_violation``)."""
    return not branch_violation(q, q_ref)


def _scaling_profile(speed: float, accel: float) -> tuple[float, float]:
    """(acceleration time s, duration s) of the fastest rest-to-rest s: 0 -> 1 with
    |ds/dt| <= speed (1/s) and |d2s/dt2| <= accel (1/s^2): a trapezoid, or a triangle."""
    if speed * speed >= accel:                 # peak speed sqrt(accel) stays under the cap
        t_acc = 1.0 / math.sqrt(accel)
        return t_acc, 2.0 * t_acc
    t_acc = speed / accel
    return t_acc, 1.0 / speed + t_acc


def _scaling(t: float, t_acc: float, duration: float, accel: float) -> float:
    """s(t) in [0, 1] of the profile of ``_scaling_profile`` (t in s)."""
    if t <= 0.0:
        return 0.0
    if t >= duration:
        return 1.0
    if t < t_acc:
        return 0.5 * accel * t * t
    if t <= duration - t_acc:
        return 0.5 * accel * t_acc * t_acc + accel * t_acc * (t - t_acc)
    return 1.0 - 0.5 * accel * (duration - t) ** 2


def _line_limits(q_start, q_goal, v_max, a_max) -> tuple[float, float] | None:
    """Largest (speed 1/s, acceleration 1/s^2) of s along q_start -> q_goal that keeps every
    joint within ``v_max`` (rad/s) and ``a_max`` (rad/s^2); None when there is nothing to move."""
    dist = np.abs(np.asarray(q_goal, float) - np.asarray(q_start, float))
    moving = dist > 1e-12
    if not np.any(moving):
        return None
    speed = float(np.min(np.asarray(v_max, float)[moving] / dist[moving]))
    accel = float(np.min(np.asarray(a_max, float)[moving] / dist[moving]))
    return speed, accel


def move_duration(q_start, q_goal, v_max, a_max) -> float:
    """Duration (s) of ``synchronized_trapezoid`` from ``q_start`` to ``q_goal`` (rad), unsampled."""
    lim = _line_limits(q_start, q_goal, v_max, a_max)
    return 0.0 if lim is None else _scaling_profile(*lim)[1]


def synchronized_trapezoid(q_start, q_goal, v_max, a_max, dt: float) -> list[np.ndarray]:
    """Joint waypoints (7,) rad, one every ``dt`` s, from ``q_start`` to ``q_goal`` (both at rest).

    All joints follow one time scaling, ``q(t) = q_start + s(t) (q_goal - q_start)``, with s
    trapezoidal in speed (a triangle for short moves) at the largest speed and acceleration
    that keep every joint within ``v_max`` (rad/s) and ``a_max`` (rad/s^2): the fastest
    straight line in joint space. The samples' finite differences (``q_start`` held before,
    ``q_goal`` held after) stay within the caps: a first difference is the mean velocity over
    a tick, a second difference a triangle-weighted mean of the acceleration over two ticks.
    Each joint moves monotonically, so its travel is exactly ``|q_goal - q_start|``. Returns
    at least one waypoint; the last is ``q_goal``.
    """
    q_start, q_goal = np.asarray(q_start, float), np.asarray(q_goal, float)
    lim = _line_limits(q_start, q_goal, v_max, a_max)
    if lim is None:
        return [q_goal.copy()]
    t_acc, duration = _scaling_profile(*lim)
    n = max(1, math.ceil(duration / dt - 1e-9))
    delta = q_goal - q_start
    path = [q_start + _scaling(k * dt, t_acc, duration, lim[1]) * delta for k in range(1, n)]
    return path + [q_goal.copy()]


# --- controller ------------------------------------------------------------------------

@dataclass(frozen=True)
class ControllerConfig:
    dt: float = 0.05                                  # s per control tick (20 Hz)
    max_joint_vel: tuple[float, ...] = FRANKA_MAX_JOINT_VEL  # rad/s, joints 1..7
    velocity_scale: float = 1.0                       # cap = scale * max_joint_vel
    max_joint_acc: tuple[float, ...] = FRANKA_MAX_JOINT_ACC  # rad/s^2, joints 1..7 (plan_to_pose)
    acceleration_scale: float = 1.0                   # plan's cap = scale * max_joint_acc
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
        if len(self.max_joint_acc) != 7 or min(self.max_joint_acc) <= 0:
            raise ControllerError(f"max_joint_acc needs 7 positive values, got {self.max_joint_acc}")
        if not 0 < self.velocity_scale <= 1.0:
            raise ControllerError(f"velocity_scale must be in (0, 1], got {self.velocity_scale}")
        if not 0 < self.acceleration_scale <= 1.0:
            raise ControllerError(f"acceleration_scale must be in (0, 1], got {self.acceleration_scale}")
        if self.dt <= 0 or self.iterations < 1:
            raise ControllerError("dt must be > 0 and iterations >= 1")
        return self


def _so3_log(E: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) rad of a rotation matrix (axis * angle, angle in [0, pi])."""
    w = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    angle = math.acos(min(1.0, max(-1.0, (np.trace(E) - 1.0) / 2.0)))
    if angle < 1e-6:
        return w
    if angle > math.pi - 1e-3:                   # sin(angle) ~ 0: the axis from the symmetric part
        B = 0.5 * (E + np.eye(3))
        i = int(np.argmax(np.diag(B)))
        axis = B[:, i] / math.sqrt(max(B[i, i], 1e-12))
        return axis * angle if np.dot(axis, w) >= 0 else -axis * angle
    return w * (angle / math.sin(angle))


class CartesianController:
    """mink IK for the pusher. Per control tick the deploy loop (pushjax.real.deploy) turns the
    policy's action into an end-effector target ``(x, y, theta)`` with ``task.ee_target`` (the
    same function as in simulation), checks it against the workspace, and calls
    ``step_to_pose(q_measured, *target_pose(ee))`` -> joint targets (7,) rad, within the joint
    limits and the joint velocity cap.

    Args:
        mjcf: a Panda MJCF path or MjSpec (joints joint1..joint7, site ``pusher``);
            None: ``mjcf/panda.xml``.
        task: the task settings (action scaling, workspace, pusher height, neutral yaw).
        config: solver settings and the joint velocity and acceleration caps.
        q_home: posture target (7,) rad, and the reference of the posture branch; default:
            the ready pose.
    """

    def __init__(self, mjcf=None, task: TaskConfig = TaskConfig(), config: ControllerConfig = ControllerConfig(),
                 q_home=None):
        self.task = task
        self.config = config.validate()
        self.model = load_arm_model(mjcf)
        m = self.model
        self._data = mujoco.MjData(m)
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in ARM_JOINTS])
        self._dofadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in ARM_JOINTS])
        self._site = m.site(PUSHER_SITE).id
        self.q_lower = np.array([m.jnt_range[m.joint(n).id, 0] for n in ARM_JOINTS]) + config.limit_margin_rad
        self.q_upper = np.array([m.jnt_range[m.joint(n).id, 1] for n in ARM_JOINTS]) - config.limit_margin_rad
        self.v_max = np.asarray(config.max_joint_vel, float) * config.velocity_scale      # rad/s
        self.a_max = np.asarray(config.max_joint_acc, float) * config.acceleration_scale  # rad/s^2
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
        """Pusher site position (3,) m and rotation (3, 3) in the base frame."""
        d = self._data
        d.qpos[self._qadr] = self._check_q(q)
        mujoco.mj_kinematics(self.model, d)
        return d.site_xpos[self._site].copy(), d.site_xmat[self._site].reshape(3, 3).copy()

    def _fk_jac(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pusher site position (3,), rotation (3, 3) and world-frame Jacobian (6, 7): rows
        (linear m/rad, angular rad/rad), columns joint1..joint7."""
        m, d = self.model, self._data
        d.qpos[self._qadr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        jac = np.zeros((6, m.nv))
        mujoco.mj_jacSite(m, d, jac[:3], jac[3:], self._site)
        return d.site_xpos[self._site].copy(), d.site_xmat[self._site].reshape(3, 3).copy(), jac[:, self._dofadr]

    def T_base_ee(self, q) -> np.ndarray:
        p, R = self.fk(q)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        return T

    def view(self, q, object_xy, target_xy, object_yaw: float, object_shape=None) -> task_lib.TaskView:
        """The task's view with the pusher from FK of ``q`` (no contact sensing); ``object_yaw``
        in rad, base frame: the object pose's yaw (read by policies trained with
        ``observe_object_yaw``; required, so that no caller feeds such a policy a yaw of 0);
        ``object_shape``: the shape descriptor (K,) m (``pushjax.footprint.support``) for
        policies trained with ``observe_object_shape``."""
        p, R = self.fk(q)
        return task_lib.TaskView(pusher_xy=p[:2], pusher_yaw=yaw_of(R, np) - self.task.neutral_yaw_rad,
                                 object_xy=np.asarray(object_xy, float), target_xy=np.asarray(target_xy, float),
                                 contact=no_contact(np), object_yaw=float(object_yaw),
                                 object_shape=None if object_shape is None else np.asarray(object_shape, float))

    def target_pose(self, ee_target) -> tuple[np.ndarray, np.ndarray]:
        """``(x, y, theta)`` -> (position (3,), rotation (3, 3)) of the pusher site."""
        x, y, theta = (float(v) for v in ee_target)
        return (np.array([x, y, self.task.pusher_height_m]),
                down_rotation(theta + self.task.neutral_yaw_rad, np))

    @staticmethod
    def pose_error(p, R, target_p, target_R) -> tuple[float, float]:
        """(position error m, rotation error rad)."""
        return float(np.linalg.norm(p - target_p)), float(rotation_angle(R, target_R, np))

    def _iterate(self, q0, target_p, target_R, n: int, dt: float, velocity_limited: bool) -> np.ndarray:
        """``n`` mink QP sub-steps of ``dt`` s from ``q0`` toward the pose: joint positions (7,)."""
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

    def _dls(self, q_seed, target_p, target_R, posture_gain: float, max_iterations: int, tol_m: float,
             tol_rad: float, settle_rad: float = math.inf) -> tuple[np.ndarray, float, float]:
        """Damped least squares with the posture pull in the null space (``pushjax.ik.dls_update``,
        the simulation's update), clipped to the joint limits: (joint positions (7,) rad, position error m,
        rotation error rad) of the last iterate.

        Stops when the pose is within ``tol_m``/``tol_rad`` and an iteration moves the joints
        by less than ``settle_rad`` (``inf``: at once), when the error stalls
        (``IK_STALL_WINDOW``/``IK_STALL_RATIO``), or after ``max_iterations``."""
        q = np.clip(np.asarray(q_seed, float), self.q_lower, self.q_upper)
        history = []
        for k in range(max_iterations + 1):
            p, R, J = self._fk_jac(q)
            r = np.concatenate([target_p - p, _so3_log(target_R @ R.T)])
            e_p, e_r = float(np.linalg.norm(r[:3])), float(np.linalg.norm(r[3:]))
            at_pose = e_p <= tol_m and e_r <= tol_rad
            if k == max_iterations or (at_pose and settle_rad == math.inf):
                break
            history.append(e_p + IK_LEVER_M * e_r)
            if not at_pose and k >= IK_STALL_WINDOW and history[-1] > IK_STALL_RATIO * history[-1 - IK_STALL_WINDOW]:
                break
            q_new = dls_update(J, r, q, self.q_home, IK_DAMPING, posture_gain, self.q_lower, self.q_upper, np,
                               max_step_rad=IK_MAX_STEP_RAD)
            if at_pose and float(np.max(np.abs(q_new - q))) < settle_rad:
                break                           # settled: return q, whose errors these are
            q = q_new
        return q, e_p, e_r

    def _solve_regularized(self, q_seed, target_p, target_R, iterations: int, tol_m: float,
                           tol_rad: float) -> tuple[np.ndarray, float, float]:
        """Converged IK with the redundant posture settled toward ``q_home``: (joint positions
        (7,) rad, position error m, rotation error rad). Phase 1 (posture pull on, which biases
        the pose by ~1e-4 m) runs until the pose is within ``SETTLE_TOL_M``/``SETTLE_TOL_RAD``
        and the joints stop moving; phase 2 (no pull: the minimum-norm correction) converges the
        pose to ``tol_m``/``tol_rad``."""
        q, _, _ = self._dls(q_seed, target_p, target_R, IK_POSTURE_GAIN, min(iterations, SETTLE_ITERATIONS),
                            max(tol_m, SETTLE_TOL_M), max(tol_rad, SETTLE_TOL_RAD), SETTLE_STEP_RAD)
        return self._dls(q, target_p, target_R, 0.0, iterations, tol_m, tol_rad)

    def _unreachable_message(self, what: str, target_p, e_p: float, e_r: float) -> str:
        return (f"{what} ({target_p[0]:.3f}, {target_p[1]:.3f}, {target_p[2]:.3f}) m is unreachable: "
                f"best IK pose is {e_p * 1000:.1f} mm / {math.degrees(e_r):.1f} deg off")

    # -- public API ------------------------------------------------------------------------
    def solve(self, q0, target_p, target_R, iterations: int = 200, tol_m: float = 1e-5) -> np.ndarray:
        """Converged, posture-regularized IK from ``q0``: joint positions (7,) rad within the
        joint limits, the pose within ``tol_m`` m and ``10 tol_m`` rad where it can be reached,
        the redundant posture pulled toward ``q_home`` in the null space. An unreachable pose
        gives the best iterate found: check it with ``fk`` (or use ``reachable``)."""
        q = self._check_q(q0, "start configuration")
        target_p, target_R = np.asarray(target_p, float), np.asarray(target_R, float)
        return self._solve_regularized(q, target_p, target_R, iterations, tol_m, 10 * tol_m)[0]

    def reachable(self, q0, target_p, target_R) -> tuple[bool, float, float]:
        """(reachable, position error m, rotation error rad) of a converged IK solve from
        ``q_home`` and, if that misses the reach tolerance, from ``q0``; the errors are the
        better solve's. The home posture goes first: from it every workspace target converged
        in <= 34 iterations, while from postures the velocity-capped step wandered into on
        large jumps a fifth of the solves ran out of iterations. At most
        ``2 * REACH_SOLVE_ITERATIONS`` iterations of ~45 us."""
        q0 = self._check_q(q0, "start configuration")
        target_p, target_R = np.asarray(target_p, float), np.asarray(target_R, float)
        c = self.config
        best = (math.inf, math.inf)
        for seed in (self.q_home, q0):
            _, e_p, e_r = self._dls(seed, target_p, target_R, IK_POSTURE_GAIN, REACH_SOLVE_ITERATIONS,
                                    REACH_SOLVE_TOL_M, REACH_SOLVE_TOL_RAD)
            if e_p <= c.reach_tolerance_m and e_r <= c.reach_tolerance_rad:
                return True, e_p, e_r
            best = min(best, (e_p, e_r), key=lambda e: e[0] + IK_LEVER_M * e[1])
        return False, best[0], best[1]

    def step_to_pose(self, q_measured, target_p, target_R) -> np.ndarray:
        """Joint targets for one tick toward a pose: within joint limits, and at most
        ``v_max * dt`` from ``q_measured``. Raises ControllerError if the pose cannot be
        reached (``reachable``: neither from ``q_home`` nor from ``q_measured``)."""
        q0 = self._check_q(q_measured, "measured joint positions")
        target_p, target_R = np.asarray(target_p, float), np.asarray(target_R, float)
        c = self.config
        q = self._iterate(q0, target_p, target_R, c.iterations, c.dt / c.iterations, velocity_limited=True)
        step = np.clip(q - q0, -self.v_max * c.dt, self.v_max * c.dt)
        q = np.clip(q0 + step, self.q_lower, self.q_upper)
        e_p, e_r = self.pose_error(*self.fk(q), target_p, target_R)
        if e_p > c.reach_tolerance_m or e_r > c.reach_tolerance_rad:
            ok, e_p, e_r = self.reachable(q0, target_p, target_R)
            if not ok:
                raise ControllerError(self._unreachable_message("end-effector target", target_p, e_p, e_r))
        return q

    def goal_configuration(self, q0, target_p, target_R, tol_m: float = 5e-4, tol_rad: float = 5e-3) -> np.ndarray:
        """The start-up move's goal: joint positions (7,) rad reaching the pose within ``tol_m``
        m / ``tol_rad`` rad, posture-regularized toward ``q_home`` (solved from ``q_home`` and
        from ``q0``), on ``q_home``'s posture branch; of those, the one ``q0`` reaches soonest.
        Raises ControllerError if the pose is unreachable or only reachable on another branch."""
        q0 = self._check_q(q0, "start configuration")
        target_p, target_R = np.asarray(target_p, float), np.asarray(target_R, float)
        seeds = [self.q_home] + ([q0] if np.max(np.abs(q0 - self.q_home)) > 1e-9 else [])
        solutions = [self._solve_regularized(s, target_p, target_R, SETTLE_ITERATIONS,
                                             GOAL_SOLVE_TOL_M, GOAL_SOLVE_TOL_RAD) for s in seeds]
        reached = [q for q, e_p, e_r in solutions if e_p <= tol_m and e_r <= tol_rad]
        if not reached:
            _, e_p, e_r = min(solutions, key=lambda s: s[1] + IK_LEVER_M * s[2])
            raise ControllerError(self._unreachable_message("pose at", target_p, e_p, e_r))
        on_branch = [q for q in reached if same_branch(q, self.q_home)]
        if not on_branch:
            raise ControllerError(f"pose at ({target_p[0]:.3f}, {target_p[1]:.3f}, {target_p[2]:.3f}) m needs a "
                                  f"posture flip: {branch_violation(reached[0], self.q_home)}")
        return min(on_branch, key=lambda q: move_duration(q0, q, self.v_max, self.a_max))

    def _check_path_height(self, path, target_p, z_start: float) -> None:
        """Raise ControllerError if a waypoint puts the pusher more than ``PLAN_MAX_DIP_M``
        below the lower of its start height and the goal height (m)."""
        floor = min(z_start, float(target_p[2])) - PLAN_MAX_DIP_M
        z_low = min(self.fk(q)[0][2] for q in path)
        if z_low < floor:
            raise ControllerError(f"the joint-space move would lower the pusher to z = {z_low:.3f} m, more than "
                                  f"{PLAN_MAX_DIP_M * 1000:.0f} mm below its start and goal: start higher up")

    def plan_to_pose(self, q0, target_p, target_R, max_ticks: int = 200, tol_m: float = 5e-4,
                     tol_rad: float = 5e-3) -> list[np.ndarray]:
        """Joint waypoints (7,) rad, one per tick (``config.dt``), from ``q0`` (at rest) to a pose.

        The goal is ``goal_configuration`` (converged within ``tol_m`` m / ``tol_rad`` rad,
        posture-regularized, on ``q_home``'s branch); the path is ``synchronized_trapezoid``:
        a straight line in joint space within ``v_max`` and ``a_max``, per tick and per
        joint, so each joint's travel is exactly ``|q_goal - q0|`` (no drift, no flip).
        Raises ControllerError (one line) if ``q0`` is off ``q_home``'s branch, the pose is
        unreachable or needs a posture flip, the move needs more than ``max_ticks`` ticks, or
        the line would lower the pusher more than ``PLAN_MAX_DIP_M`` below its start and goal."""
        q0 = self._check_q(q0, "start configuration")
        reason = branch_violation(q0, self.q_home)
        if reason:
            raise ControllerError(f"start posture is off the home posture's branch ({reason}): "
                                  "move the arm near its home posture first")
        target_p, target_R = np.asarray(target_p, float), np.asarray(target_R, float)
        q_goal = self.goal_configuration(q0, target_p, target_R, tol_m, tol_rad)
        path = synchronized_trapezoid(q0, q_goal, self.v_max, self.a_max, self.config.dt)
        if len(path) > max_ticks:
            raise ControllerError(f"the move to the pose needs {len(path)} ticks, more than max_ticks={max_ticks}")
        self._check_path_height(path, target_p, float(self.fk(q0)[0][2]))
        return path
