"""Check a robot MJCF against Franka's published kinematics before it drives a real Panda.

The deployment loop turns measured joint readings into the pusher pose with the robot MJCF
(``CartesianController``) and turns poses back into joint commands. If the model's joint
zeros or axes differ from Franka's (one public description offsets joint 6 by pi/2 and
joint 7 by pi/4), every real reading is misread: the loop would push somewhere else, or
drive a joint into its limit. ``load_robot_model`` refuses such a model with a one-line
``RobotModelError`` that names the first joint that differs and what to change.

Reference: Franka's modified Denavit-Hartenberg table (Craig's convention,
``/work/shared/notes/franka-facts.md``): link frame i in frame i-1 is
``T = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i)``; the flange is ``Tz(0.107)`` after link 7
and the Franka Hand is mounted on it rotated -pi/4 about the flange z axis.

The model's flange frame: the frame of body ``hand`` turned back by the hand's -pi/4 mount
(``T_base_hand @ Rz(+pi/4)``) where the model has a ``hand`` body, else the frame of the
body carrying ``joint7`` moved 0.107 m along its z axis. The base frame is the MJCF world.

Diagnosis of a mismatch (frame conventions of the bodies do not matter): joint i's axis
line in the base frame depends only on joints 1..i-1, so the axis lines of the model
(``xaxis``/``xanchor``) are compared with Franka's (the z axes of the DH link frames) for
joints 1..7 in order. The first joint whose axis is reversed is named itself; the first
whose axis direction is rotated about the previous joint's axis names the previous joint's
zero (with the offset's size); an axis displaced sideways names the link leading to it. If
all seven axes agree, the difference is after joint 7: joint 7's zero (a rotation about the
flange z axis) or the flange/hand mount.

Units: metres, radians (messages in mm and degrees).
"""
from __future__ import annotations

import math
import os
import pathlib

import mink
import mujoco
import numpy as np

from pushjax.config import MJCF_DIR
from pushjax.errors import PushjaxError, first_line
from pushjax.geometry import rotation_angle
from pushjax.franka import FRANKA_Q_LOWER, FRANKA_Q_UPPER, READY_Q  # rad, joints 1..7
from pushjax.scene import ARM_JOINTS, PUSHER_SITE

PANDA_XML = MJCF_DIR / "panda.xml"

# Franka's modified DH parameters per joint: (a_{i-1} m, d_i m, alpha_{i-1} rad).
FRANKA_MDH = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
)
FLANGE_D_M = 0.107                 # flange along link 7's z axis
HAND_YAW_RAD = -math.pi / 4        # Franka Hand mount about the flange z axis
HAND_BODY = "hand"
POS_TOL_M = 1e-3                   # flange position / axis-line distance tolerance
ROT_TOL_RAD = math.radians(0.5)    # flange rotation / axis direction tolerance
LIMIT_TOL_RAD = 1e-3               # model range may exceed Franka's by this much
N_RANDOM_CONFIGS = 10
CONFIG_SEED = 0


class RobotModelError(PushjaxError, ValueError):
    """The robot MJCF cannot stand for a Franka Panda; the one-line message says why and what to do."""


# --- Franka's kinematics (numpy) ---------------------------------------------------------

def rot_x(angle_rad: float) -> np.ndarray:
    """4x4 homogeneous rotation about x (mink.SO3)."""
    return mink.SE3.from_rotation(mink.SO3.from_x_radians(angle_rad)).as_matrix()


def rot_z(angle_rad: float) -> np.ndarray:
    """4x4 homogeneous rotation about z (mink.SO3)."""
    return mink.SE3.from_rotation(mink.SO3.from_z_radians(angle_rad)).as_matrix()


def trans(x_m: float = 0.0, y_m: float = 0.0, z_m: float = 0.0) -> np.ndarray:
    """4x4 homogeneous translation, m."""
    return mink.SE3.from_translation(np.array([x_m, y_m, z_m])).as_matrix()


def mdh_transform(a_m: float, d_m: float, alpha_rad: float, theta_rad: float) -> np.ndarray:
    """Craig's modified DH link transform ``T_prev_link = Rx(alpha) Tx(a) Rz(theta) Tz(d)``."""
    return rot_x(alpha_rad) @ trans(x_m=a_m) @ rot_z(theta_rad) @ trans(z_m=d_m)


def franka_link_frames(q) -> np.ndarray:
    """Franka's link frames for joint angles ``q`` (7,) rad: (8, 4, 4), ``T_base_link1`` ..
    ``T_base_link7`` then ``T_base_flange`` (base frame = link 0)."""
    q = _check_q(q)
    T_base_link = np.eye(4)
    out = []
    for (a, d, alpha), qi in zip(FRANKA_MDH, q):
        T_base_link = T_base_link @ mdh_transform(a, d, alpha, qi)
        out.append(T_base_link)
    out.append(T_base_link @ trans(z_m=FLANGE_D_M))
    return np.stack(out)


def franka_T_base_flange(q) -> np.ndarray:
    """Franka's flange pose (4, 4) in the base frame for joint angles ``q`` (7,) rad."""
    return franka_link_frames(q)[-1]


def validation_configs(n_random: int = N_RANDOM_CONFIGS, seed: int = CONFIG_SEED) -> np.ndarray:
    """Joint configurations (n, 7) rad the model is checked at: zeros, the ready pose and
    ``n_random`` fixed draws uniform within Franka's limits."""
    rng = np.random.default_rng(seed)
    rand = rng.uniform(FRANKA_Q_LOWER, FRANKA_Q_UPPER, size=(n_random, 7))
    return np.vstack([np.zeros(7), np.asarray(READY_Q), rand])


def _check_q(q) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64).reshape(-1)
    if q.shape != (7,) or not np.all(np.isfinite(q)):
        raise ValueError(f"joint angles must be 7 finite values (rad), got {q}")
    return q


# --- the model's kinematics ----------------------------------------------------------------

class _ModelKinematics:
    """Forward kinematics of an arm MjModel: flange pose and joint axis lines, base frame."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        self.jids = [model.joint(n).id for n in ARM_JOINTS]
        self.qadr = [int(model.jnt_qposadr[j]) for j in self.jids]
        hand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, HAND_BODY)
        if hand >= 0:
            self.flange_body, self.T_body_flange = hand, rot_z(-HAND_YAW_RAD)
        else:
            self.flange_body, self.T_body_flange = int(model.jnt_bodyid[self.jids[-1]]), trans(z_m=FLANGE_D_M)

    def set(self, q) -> None:
        self.data.qpos[:] = self.model.qpos0
        self.data.qpos[self.qadr] = _check_q(q)
        mujoco.mj_kinematics(self.model, self.data)

    def T_base_flange(self) -> np.ndarray:
        b = self.flange_body
        T_base_body = np.eye(4)
        T_base_body[:3, :3] = self.data.xmat[b].reshape(3, 3)
        T_base_body[:3, 3] = self.data.xpos[b]
        return T_base_body @ self.T_body_flange

    def axis(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Joint ``i`` (0-based) axis: (unit direction (3,), a point on it (3,) m)."""
        j = self.jids[i]
        w = self.data.xaxis[j].copy()
        return w / np.linalg.norm(w), self.data.xanchor[j].copy()


def pose_error(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """(position error m, rotation angle rad) between two 4x4 poses."""
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), float(rotation_angle(T_a[:3, :3], T_b[:3, :3], np))


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    return float(math.acos(min(1.0, max(-1.0, float(np.dot(u, v))))))


def _signed_angle_about(u: np.ndarray, v: np.ndarray, axis: np.ndarray) -> float:
    """Angle (rad) that turns ``u`` into ``v`` about ``axis`` (components along ``axis`` dropped)."""
    u_p, v_p = u - np.dot(u, axis) * axis, v - np.dot(v, axis) * axis
    return float(math.atan2(np.dot(axis, np.cross(u_p, v_p)), np.dot(u_p, v_p)))


def _line_distance(p: np.ndarray, p_line: np.ndarray, w_line: np.ndarray) -> float:
    """Distance (m) of point ``p`` from the line through ``p_line`` along unit ``w_line``."""
    return float(np.linalg.norm(np.cross(p - p_line, w_line)))


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _diagnose_axis(i: int, w_m, p_m, w_d, p_d, w_prev) -> str | None:
    """What is wrong with joint ``i``'s (0-based) axis line, or None when it agrees."""
    name = ARM_JOINTS[i]
    if _angle(-w_m, w_d) <= ROT_TOL_RAD:
        return (f"{name} turns the other way than Franka's (its axis is reversed): flip {name}'s axis "
                "in the MJCF")
    if _angle(w_m, w_d) > ROT_TOL_RAD:
        if i == 0:
            return (f"{name}'s axis is {math.degrees(_angle(w_m, w_d)):.1f} deg off the base z axis: "
                    "the robot base (link0) must be the MJCF world frame")
        prev = ARM_JOINTS[i - 1]
        delta = _signed_angle_about(w_d, w_m, w_prev)
        # Rodrigues: w_d turned by delta about w_prev; a match means prev's zero is offset.
        k = w_prev
        w_rot = (w_d * math.cos(delta) + np.cross(k, w_d) * math.sin(delta)
                 + k * np.dot(k, w_d) * (1 - math.cos(delta)))
        if _angle(w_rot, w_m) <= ROT_TOL_RAD:
            return (f"{prev}'s zero is off: the model's {prev} = 0 is Franka's {prev} = {math.degrees(delta):+.1f} deg; "
                    f"remove that offset ({prev}'s ref or a body quat after it) so that q = 0 is Franka's zero pose")
        return (f"{name}'s axis direction differs from Franka's by {math.degrees(_angle(w_m, w_d)):.1f} deg: "
                f"check {name}'s axis and the orientation of its body")
    dist = _line_distance(p_m, p_d, w_d)
    if dist > POS_TOL_M:
        link = f"the link from {ARM_JOINTS[i - 1]} to {name}" if i else f"{name}'s position on the base"
        return f"{name}'s axis is {dist * 1000:.1f} mm from Franka's: fix {link} (Franka's DH a/d values)"
    return None


def _diagnose_flange(T_m_list, T_d_list) -> str:
    """All seven axes agree: explain a flange mismatch (joint7's zero, or the flange/hand mount)."""
    T_flange_m = [np.linalg.inv(T_d) @ T_m for T_m, T_d in zip(T_m_list, T_d_list)]
    yaws = [math.atan2(D[1, 0], D[0, 0]) for D in T_flange_m]
    pure_yaw = all(np.linalg.norm(D[:3, 3]) <= POS_TOL_M and pose_error(D, rot_z(yaws[0]))[1] <= ROT_TOL_RAD
                   for D in T_flange_m)
    if pure_yaw and abs(_wrap(yaws[0])) > ROT_TOL_RAD:
        return (f"joint7's zero is off: the model's joint7 = 0 is Franka's joint7 = {math.degrees(_wrap(yaws[0])):+.1f} deg "
                f"(or the hand is not mounted at {math.degrees(HAND_YAW_RAD):.0f} deg about the flange); remove that "
                "offset (joint7's ref or the link7/hand body quat)")
    e_p, e_r = pose_error(T_m_list[0], T_d_list[0])
    return (f"the flange is {e_p * 1000:.1f} mm / {math.degrees(e_r):.1f} deg off Franka's: body '{HAND_BODY}' must sit "
            f"{FLANGE_D_M} m along link7's z axis, rotated {math.degrees(HAND_YAW_RAD):.0f} deg about it")


def kinematics_mismatch(model: mujoco.MjModel, configs=None) -> str | None:
    """None when the model's flange matches Franka's DH flange within 1 mm / 0.5 deg at every
    configuration (default ``validation_configs()``); else what differs (first joint named)."""
    configs = validation_configs() if configs is None else np.asarray(configs, float)
    kin = _ModelKinematics(model)
    T_m_list, T_d_list, bad = [], [], False
    for q in configs:
        kin.set(q)
        T_m, T_d = kin.T_base_flange(), franka_T_base_flange(q)
        T_m_list.append(T_m)
        T_d_list.append(T_d)
        e_p, e_r = pose_error(T_m, T_d)
        bad = bad or e_p > POS_TOL_M or e_r > ROT_TOL_RAD
    if not bad:
        return None
    for i in range(7):
        for q in configs:
            kin.set(q)
            frames = franka_link_frames(q)
            w_m, p_m = kin.axis(i)
            w_prev = frames[i - 1][:3, 2] if i else np.array([0.0, 0.0, 1.0])
            why = _diagnose_axis(i, w_m, p_m, frames[i][:3, 2], frames[i][:3, 3], w_prev)
            if why:
                return why
    return _diagnose_flange(T_m_list, T_d_list)


# --- loading --------------------------------------------------------------------------------



def _check_structure(path: pathlib.Path) -> None:
    """Joints joint1..joint7 and site ``pusher`` are present (before compiling the arm)."""
    if not path.is_file():
        raise RobotModelError(f"robot MJCF {path} not found: pass a Panda MJCF (e.g. {PANDA_XML}) with --robot-xml")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # noqa: BLE001 - MuJoCo raises plain ValueError/Exception
        raise RobotModelError(f"robot MJCF {path} does not parse: {first_line(exc)}") from None
    names = {j.name for j in spec.joints}
    missing = [n for n in ARM_JOINTS if n not in names]
    if missing:
        raise RobotModelError(f"robot MJCF {path} has no joint(s) {', '.join(missing)}: a Panda model needs hinge "
                              "joints named joint1..joint7 (rename its joints)")
    if spec.site(PUSHER_SITE) is None:
        raise RobotModelError(f"robot MJCF {path} has no site '{PUSHER_SITE}': add one at the pusher tip "
                              "(the Franka Hand's TCP is 0.1034 m along the flange z axis)")


def _check_joint_types(model: mujoco.MjModel, label) -> None:
    for n in ARM_JOINTS:
        if model.jnt_type[model.joint(n).id] != mujoco.mjtJoint.mjJNT_HINGE:
            raise RobotModelError(f"robot MJCF {label}: {n} is not a hinge joint; a Panda's joints are all hinges")


def joint_limits(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(lower (7,), upper (7,)) joint position limits in rad from the model's ``jnt_range``,
    joints joint1..joint7; a joint without a range gets Franka's published limits."""
    lo, hi = np.array(FRANKA_Q_LOWER), np.array(FRANKA_Q_UPPER)
    for i, n in enumerate(ARM_JOINTS):
        j = model.joint(n).id
        if model.jnt_limited[j]:
            lo[i], hi[i] = model.jnt_range[j]
    return lo, hi


def _check_limits(model: mujoco.MjModel, label) -> None:
    """The model's joint ranges lie within Franka's (a wider range would let the loop command
    positions the real robot refuses, and loosen the deploy loop's joint-limit margin)."""
    lo, hi = joint_limits(model)
    for i, n in enumerate(ARM_JOINTS):
        if lo[i] < FRANKA_Q_LOWER[i] - LIMIT_TOL_RAD or hi[i] > FRANKA_Q_UPPER[i] + LIMIT_TOL_RAD:
            raise RobotModelError(f"robot MJCF {label}: {n}'s range [{lo[i]:.4f}, {hi[i]:.4f}] rad exceeds Franka's "
                                  f"[{FRANKA_Q_LOWER[i]}, {FRANKA_Q_UPPER[i]}] rad: use Franka's limits")


def validate_arm_model(model: mujoco.MjModel, label="model") -> mujoco.MjModel:
    """Raise RobotModelError unless the compiled arm model's joints are hinges, its kinematics
    match Franka's (joint zeros and axes) and its joint ranges lie within Franka's."""
    _check_joint_types(model, label)
    why = kinematics_mismatch(model)
    if why:
        raise RobotModelError(f"robot MJCF {label} does not match Franka's kinematics: {why}")
    _check_limits(model, label)
    return model


def load_robot_model(path: str | os.PathLike | None = None) -> mujoco.MjModel:
    """The validated arm-only MjModel of a Panda MJCF (default ``mjcf/panda.xml``).

    Raises RobotModelError (one line) for a missing/unparsable file, missing joints
    joint1..joint7 or site ``pusher``, kinematics that differ from Franka's, or joint ranges
    wider than Franka's."""
    from pushjax.real.controller import ControllerError, load_arm_model
    path = PANDA_XML if path is None else pathlib.Path(path)
    _check_structure(path)
    try:
        model = load_arm_model(path)
    except ControllerError as exc:
        raise RobotModelError(f"robot MJCF {path}: {first_line(exc)}") from None
    return validate_arm_model(model, path)
