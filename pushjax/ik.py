"""Inverse kinematics in JAX: a Cartesian pusher target -> Panda joint targets, under jit.

Forward kinematics is built once from the MjModel's kinematic chain (body offsets, hinge
axes, the ``pusher`` site), so it is exact for whatever Panda MJCF is loaded and does not
depend on the physics backend (MJX-JAX, MJX-Warp or C MuJoCo). The solver is damped least
squares on the 6-D pose error, with a pull toward a home posture for the redundant
elbow projected into the Jacobian's null space (so it does not bias the pose):

    J+ = J^T (J J^T + lambda^2 I)^-1,   dq = -J+ r + (I - J+ J) mu (q_home - q)

The target pose is the pusher site at (x, y, height) pointing straight down (roll and
pitch fixed) with yaw ``neutral_yaw + theta``. Units: metres, radians.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from pushjax.errors import PushjaxError
from pushjax.geometry import down_rotation, quat_to_mat, rotation_angle
from pushjax.scene import ARM_JOINTS, PUSHER_SITE


def _axis_angle(axis, angle):
    """Rotation matrix about a unit axis (jnp)."""
    x, y, z = axis[0], axis[1], axis[2]
    c, s = jnp.cos(angle), jnp.sin(angle)
    C = 1.0 - c
    return jnp.array([
        [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
        [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
        [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
    ])


MAX_STEP_RAD = 0.2  # largest joint change per iteration: keeps big corrections stable


def dls_update(J, err, q, q_home, damping, posture_gain, q_lower, q_upper, xp, max_step_rad=MAX_STEP_RAD):
    """One damped-least-squares IK iteration, for numpy and jax.numpy (``xp``): the joint
    positions (7,) after the step ``J^+ err`` (``J^+ = J^T (J J^T + damping^2 I)^-1``) plus the
    posture pull ``posture_gain (q_home - q)`` projected into the null space (``(I - J^+ J)``),
    scaled so no joint moves more than ``max_step_rad``, clipped to the joint limits.
    ``J``: (6, 7) Jacobian (linear rows m/rad, angular rad/rad); ``err``: (6,) target minus
    current (position m, rotation vector rad). The simulation's IK (``PandaKinematics.solve``)
    and the robot controller's converged solve (``pushjax.real.controller``) both step with it."""
    J_pinv = J.T @ xp.linalg.solve(J @ J.T + damping ** 2 * xp.eye(6), xp.eye(6))
    null = xp.eye(7) - J_pinv @ J
    dq = J_pinv @ err + null @ (posture_gain * (q_home - q))
    dq = dq * xp.minimum(1.0, max_step_rad / (xp.max(xp.abs(dq)) + 1e-12))
    return xp.clip(q + dq, q_lower, q_upper)


class IKError(PushjaxError, RuntimeError):
    """The model has no kinematic chain the IK understands."""


@dataclass(frozen=True)
class PandaKinematics:
    """Forward kinematics and DLS IK of the chain world -> ... -> pusher site.

    Only hinge joints ``joint1``..``joint7`` are expected along the chain; other bodies
    contribute their fixed offsets.
    """

    body_pos: tuple          # per chain body: (3,) offset in the parent
    body_rot: tuple          # per chain body: (3,3)
    joint_index: tuple       # per chain body: index 0..6 of its arm joint, or -1
    joint_axis: tuple        # per chain body: (3,) hinge axis (body frame)
    joint_pos: tuple         # per chain body: (3,) hinge anchor (body frame)
    site_pos: np.ndarray
    site_rot: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray

    @staticmethod
    def from_model(model: mujoco.MjModel) -> "PandaKinematics":
        try:
            site = model.site(PUSHER_SITE).id
            arm = [model.joint(n).id for n in ARM_JOINTS]
        except KeyError as exc:
            raise IKError(f"the model needs a site '{PUSHER_SITE}' and joints joint1..joint7: {exc}") from None
        chain = []
        b = int(model.site_bodyid[site])
        while b != 0:
            chain.append(b)
            b = int(model.body_parentid[b])
        chain.reverse()
        pos, rot, jidx, jaxis, jpos = [], [], [], [], []
        for b in chain:
            pos.append(np.array(model.body_pos[b]))
            rot.append(quat_to_mat(model.body_quat[b]))
            j_in_body = [j for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])]
            idx = -1
            for j in j_in_body:
                if j in arm:
                    if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                        raise IKError(f"joint {model.joint(j).name} is not a hinge")
                    idx = arm.index(j)
                else:
                    raise IKError(f"unexpected joint {model.joint(j).name!r} on the arm chain")
            jidx.append(idx)
            jaxis.append(np.array(model.jnt_axis[j_in_body[0]]) if idx >= 0 else np.zeros(3))
            jpos.append(np.array(model.jnt_pos[j_in_body[0]]) if idx >= 0 else np.zeros(3))
        if sorted(i for i in jidx if i >= 0) != list(range(7)):
            raise IKError("joint1..joint7 must all lie on the chain from the base to the pusher site")
        rng = np.array([model.jnt_range[j] for j in arm])
        return PandaKinematics(tuple(pos), tuple(rot), tuple(jidx), tuple(jaxis), tuple(jpos),
                               np.array(model.site_pos[site]), quat_to_mat(model.site_quat[site]),
                               rng[:, 0].copy(), rng[:, 1].copy())

    # -- forward kinematics --------------------------------------------------------------
    def fk(self, q):
        """Pusher site position (3,) and rotation (3, 3) in the base frame for arm joints q (7,)."""
        R = jnp.eye(3)
        p = jnp.zeros(3)
        for bp, br, ji, ax, ja in zip(self.body_pos, self.body_rot, self.joint_index,
                                      self.joint_axis, self.joint_pos):
            p = p + R @ bp
            R = R @ br
            if ji >= 0:
                Rj = _axis_angle(ax, q[ji])
                p = p + R @ (ja - Rj @ ja)
                R = R @ Rj
        p = p + R @ self.site_pos
        R = R @ self.site_rot
        return p, R

    def _residual(self, q, target_p, target_R):
        p, R = self.fk(q)
        E = target_R @ R.T
        rot_err = 0.5 * jnp.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
        return jnp.concatenate([p - target_p, -rot_err])

    def solve(self, q0, target_p, target_yaw, q_home, *, iterations: int = 3,
              damping: float = 1e-2, posture_gain: float = 0.1):
        """Joint targets (7,) moving the pusher site to ``target_p`` pointing down with
        ``target_yaw`` (world yaw, rad), starting from ``q0``. Fixed iteration count (jit).

        One compiled program per chain structure, iteration count and argument dtypes
        (``_solve`` takes the kinematics as an argument, not as constants), so eager calls from
        any ``TaskModel`` or robot reuse it: an eager ``fori_loop`` over a new closure compiles,
        and JAX keeps, a new program on every call (~410 memory maps each on CPU; about 160 of
        them exhausted vm.max_map_count in an ``eval.py --compare`` run of 180 objects x
        checkpoints, NOTES.md, seventeenth session)."""
        return _solve(self, q0, target_p, target_yaw, q_home, iterations, damping, posture_gain)

    def pose_error(self, q, target_p, target_yaw):
        """(position error m, orientation error rad) of q against a down-pointing target."""
        p, R = self.fk(q)
        ang = rotation_angle(R, down_rotation(target_yaw, jnp), jnp)
        return jnp.linalg.norm(p - target_p), ang


# A pytree: the chain's arrays are leaves, its structure (which bodies carry which joint) is static.
jax.tree_util.register_dataclass(
    PandaKinematics, meta_fields=["joint_index"],
    data_fields=["body_pos", "body_rot", "joint_axis", "joint_pos", "site_pos", "site_rot", "q_lower", "q_upper"])


@functools.partial(jax.jit, static_argnums=(5,))
def _solve(kin: PandaKinematics, q0, target_p, target_yaw, q_home, iterations: int, damping, posture_gain):
    """``PandaKinematics.solve``: ``iterations`` damped-least-squares steps (``dls_update``)."""
    target_R = down_rotation(target_yaw, jnp)

    def body(_, q):
        r = kin._residual(q, target_p, target_R)          # current minus target
        J = jax.jacfwd(kin._residual)(q, target_p, target_R)
        return dls_update(J, -r, q, q_home, damping, posture_gain, kin.q_lower, kin.q_upper, jnp)

    return jax.lax.fori_loop(0, iterations, body, q0)
