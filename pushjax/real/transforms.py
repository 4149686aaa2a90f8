"""Rigid-transform helpers shared by perception and hand-eye calibration.

Conventions
-----------
* A pose is a 4x4 homogeneous ``numpy.float64`` matrix named ``T_a_b``: the
  pose of frame ``b`` expressed in frame ``a``, so ``p_a = T_a_b @ p_b``.
* Translations are in metres, angles in radians unless a name says ``_deg``.
"""

from __future__ import annotations

import cv2
import mink
import numpy as np

from pushjax.geometry import rotation_angle, yaw_of

__all__ = [
    "make_T",
    "invert_T",
    "is_rotation",
    "rotation_angle_rad",
    "rotation_angle_deg",
    "yaw_from_T",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotvec_to_R",
    "T_from_rvec_tvec",
    "rvec_tvec_from_T",
]


def make_T(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Build a 4x4 homogeneous transform from a 3x3 rotation ``R`` and a
    translation ``p`` (3,) in metres."""
    R = np.asarray(R, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64).reshape(-1)
    if R.shape != (3, 3):
        raise ValueError(f"R must be 3x3, got shape {R.shape}")
    if p.shape != (3,):
        raise ValueError(f"p must have 3 elements, got shape {p.shape}")
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def invert_T(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform: ``invert_T(T_a_b) == T_b_a``.

    Uses the closed form ``[R^T, -R^T p]``, assuming ``T`` is rigid."""
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"T must be 4x4, got shape {T.shape}")
    R = T[:3, :3]
    p = T[:3, 3]
    return make_T(R.T, -R.T @ p)


def is_rotation(R: np.ndarray, tol: float = 1e-6) -> bool:
    """True if ``R`` is a 3x3 proper rotation (orthonormal, det = +1) to ``tol``."""
    R = np.asarray(R, dtype=np.float64)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        return False
    return bool(
        np.allclose(R.T @ R, np.eye(3), atol=tol) and abs(np.linalg.det(R) - 1.0) < tol
    )


def rotation_angle_rad(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Geodesic angle in **radians**, in [0, pi], of the relative rotation
    ``R_a^T R_b``. Accepts 3x3 rotations or 4x4 transforms (rotation part used)."""
    return float(rotation_angle(np.asarray(R_a, np.float64)[:3, :3], np.asarray(R_b, np.float64)[:3, :3], np))


def rotation_angle_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Same as :func:`rotation_angle_rad` but in **degrees**."""
    return float(np.degrees(rotation_angle_rad(R_a, R_b)))


def yaw_from_T(T_a_b: np.ndarray) -> float:
    """Yaw (radians, in (-pi, pi]) of frame ``b`` about the z axis of frame ``a``.

    Computed as ``atan2(R[1,0], R[0,0])``, i.e. the heading of ``b``'s x axis
    projected onto ``a``'s xy plane (ZYX Euler yaw)."""
    return float(yaw_of(np.asarray(T_a_b, dtype=np.float64)[:3, :3], np))


def rot_x(a: float) -> np.ndarray:
    """3x3 rotation by ``a`` radians about x (mink.SO3)."""
    return mink.SO3.from_x_radians(a).as_matrix()


def rot_y(a: float) -> np.ndarray:
    """3x3 rotation by ``a`` radians about y (mink.SO3)."""
    return mink.SO3.from_y_radians(a).as_matrix()


def rot_z(a: float) -> np.ndarray:
    """3x3 rotation by ``a`` radians about z (mink.SO3)."""
    return mink.SO3.from_z_radians(a).as_matrix()


def rotvec_to_R(rvec: np.ndarray) -> np.ndarray:
    """Axis-angle vector (3,), radians, to a 3x3 rotation (cv2.Rodrigues)."""
    R, _ = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64).reshape(3, 1))
    return R


def T_from_rvec_tvec(rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    """OpenCV ``(rvec, tvec)`` (axis-angle radians, metres) to a 4x4 transform.

    For ``cv2.solvePnP`` output this is ``T_cam_object``."""
    return make_T(rotvec_to_R(rvec), np.asarray(tvec, dtype=np.float64).reshape(3))


def rvec_tvec_from_T(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """4x4 transform to OpenCV ``(rvec, tvec)``, each of shape (3, 1)."""
    T = np.asarray(T, dtype=np.float64)
    rvec, _ = cv2.Rodrigues(np.ascontiguousarray(T[:3, :3]))
    return rvec.reshape(3, 1), T[:3, 3].reshape(3, 1).copy()
