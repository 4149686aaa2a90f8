"""Rotation helpers written once for numpy and jax.numpy (``xp``), used by the task, the IK,
the controller, hand-eye calibration and perception.

Frames: world = robot base (z up). Angles in radians.
"""
from __future__ import annotations

import mujoco
import numpy as np


def down_rotation(yaw, xp):
    """``Rz(yaw) @ Rx(pi)`` (3, 3): a frame pointing straight down (its z = -world z) with
    yaw ``yaw`` about world z."""
    c, s = xp.cos(yaw), xp.sin(yaw)
    z, one = xp.zeros_like(c), xp.ones_like(c)
    return xp.stack([xp.stack([c, s, z]), xp.stack([s, -c, z]), xp.stack([z, z, -one])])


def yaw_of(R, xp):
    """Yaw about the parent z axis of a rotation (3x3, or the rotation part of a 4x4), in
    (-pi, pi]: the heading of the frame's x axis in the parent xy plane (ZYX Euler yaw)."""
    return xp.arctan2(R[..., 1, 0], R[..., 0, 0])


def tilt_of(R, xp):
    """Angle in [0, pi] (rad) between a frame's z axis and its parent's z axis (the vertical
    for a body in the world frame)."""
    return xp.arccos(xp.clip(R[..., 2, 2], -1.0, 1.0))


def rotation_angle(R_a, R_b, xp):
    """Geodesic angle in [0, pi] of the relative rotation ``R_a^T R_b`` (3x3 each)."""
    c = (xp.trace(xp.swapaxes(R_a, -1, -2) @ R_b, axis1=-2, axis2=-1) - 1.0) / 2.0
    return xp.arccos(xp.clip(c, -1.0, 1.0))


def quat_to_mat(q) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion ``(w, x, y, z)`` (MuJoCo's convention)."""
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(q, np.float64))
    return out.reshape(3, 3)
