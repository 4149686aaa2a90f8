"""Eye-to-hand calibration: a fixed camera observing a tag on the end effector.

During calibration an AprilTag is rigidly mounted on the robot's end effector
(``ee``) and the fixed external camera (``cam``) observes it at several robot
poses. For every station i we know ``T_base_ee[i]`` (forward kinematics) and
``T_cam_tag[i]`` (tag detection). The unknowns are the constant camera pose
``T_base_cam`` and the constant tag mount ``T_ee_tag``, tied by

    T_ee_tag = inv(T_base_ee[i]) @ T_base_cam @ T_cam_tag[i]   for all i.

Using OpenCV's eye-in-hand solver for eye-to-hand
-------------------------------------------------
``cv2.calibrateHandEye(R_g2b, t_g2b, R_t2c, t_t2c)`` returns X = cam2gripper
assuming ``T_base_gripper[i] @ X @ T_cam_target[i]`` is constant (the target
fixed in the world). Substituting ``T_base_gripper[i] := T_ee_base[i] =
inv(T_base_ee[i])`` and ``T_cam_target[i] := T_cam_tag[i]`` turns that
constraint into ``inv(T_base_ee[i]) @ X @ T_cam_tag[i] = const``, which is
exactly the eye-to-hand constraint above with ``X = T_base_cam``. So we pass
the *inverse* robot poses as "gripper2base" and read the result as
``T_base_cam``. (Verified by tests on synthetic data.)

All poses are 4x4 float64, ``T_a_b`` maps frame-b points into frame a;
metres and radians.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Sequence

import cv2
import numpy as np

from pushjax.errors import PushjaxError
from pushjax.geometry import rotation_angle
from pushjax.real.transforms import invert_T, is_rotation, make_T, rotvec_to_R

__all__ = [
    "CalibrationError",
    "HandEyeCalibration",
    "calibrate_eye_to_hand",
    "handeye_residuals",
    "check_motion_diversity",
    "CalibrationRecorder",
    "record_pairs",
    "suggest_calibration_poses",
    "FORMAT_VERSION",
]

FORMAT_VERSION = 1
_FORMAT_NAME = "pushjax.handeye"
_NPZ_FORMAT_NAME = "pushjax.handeye_pairs"
_ROT_TOL = 1e-5

_METHODS = {
    "tsai": cv2.CALIB_HAND_EYE_TSAI,
    "park": cv2.CALIB_HAND_EYE_PARK,
    "horaud": cv2.CALIB_HAND_EYE_HORAUD,
    "andreff": cv2.CALIB_HAND_EYE_ANDREFF,
    "daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
}


class CalibrationError(PushjaxError, RuntimeError):
    """Calibration failed, or a calibration file/data set is invalid."""


def _check_T(T, what: str, tol: float = _ROT_TOL) -> np.ndarray:
    """Return ``T`` as a (4,4) float64 rigid transform or raise CalibrationError."""
    try:
        T = np.array(T, dtype=np.float64)  # copy: callers' arrays are never aliased
    except (TypeError, ValueError) as e:
        raise CalibrationError(f"{what} is not a numeric 4x4 matrix: {e}") from None
    if T.shape != (4, 4):
        raise CalibrationError(f"{what} must be 4x4, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise CalibrationError(f"{what} contains NaN or inf")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=tol):
        raise CalibrationError(f"{what} last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    if not is_rotation(T[:3, :3], tol=tol):
        raise CalibrationError(
            f"{what} rotation is not orthonormal with det +1 "
            f"(|R^T R - I|max = {np.abs(T[:3, :3].T @ T[:3, :3] - np.eye(3)).max():.2e}, "
            f"det = {np.linalg.det(T[:3, :3]):.6f})"
        )
    return T


@dataclass(frozen=True, eq=False)
class HandEyeCalibration:
    """Result of eye-to-hand calibration.

    T_base_cam: (4,4) pose of the camera (OpenCV optical frame: x right,
        y down, z forward) in the robot base frame, metres.
    method: hand-eye solver name ("tsai", "park", ...).
    n_pairs: number of (robot pose, tag pose) pairs used.
    residual_mm: RMS deviation (mm) of the per-pair implied tag mount
        translation ``inv(T_base_ee) @ T_base_cam @ T_cam_tag`` from its mean.
    residual_deg: RMS deviation (degrees) of its rotation from the mean rotation.
    T_ee_tag: (4,4) estimated tag mount on the end effector (mean), or None.
    """

    T_base_cam: np.ndarray
    method: str = "tsai"
    n_pairs: int = 0
    residual_mm: float = float("nan")
    residual_deg: float = float("nan")
    T_ee_tag: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "T_base_cam", _check_T(self.T_base_cam, "T_base_cam"))
        if self.T_ee_tag is not None:
            object.__setattr__(self, "T_ee_tag", _check_T(self.T_ee_tag, "T_ee_tag"))
        self.T_base_cam.setflags(write=False)
        if self.T_ee_tag is not None:
            self.T_ee_tag.setflags(write=False)

    def to_dict(self) -> dict:
        """JSON-serialisable dict (see :meth:`save`)."""
        return {
            "format": _FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "description": "Eye-to-hand calibration. T_base_cam = pose of the camera "
            "(OpenCV optical frame) in the robot base frame; p_base = T_base_cam @ p_cam. "
            "Units: metres; residuals in mm and degrees.",
            "method": self.method,
            "n_pairs": int(self.n_pairs),
            "residual_mm": float(self.residual_mm),
            "residual_deg": float(self.residual_deg),
            "T_base_cam": self.T_base_cam.tolist(),
            "T_ee_tag": None if self.T_ee_tag is None else self.T_ee_tag.tolist(),
        }

    def save(self, path: str | Path) -> Path:
        """Write the calibration as human-readable JSON. Returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> "HandEyeCalibration":
        """Read a calibration written by :meth:`save`.

        Raises CalibrationError naming the file for: missing file, invalid
        JSON, wrong format/version, missing keys, or a non-rigid transform.
        """
        path = Path(path)
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise CalibrationError(f"calibration file not found: {path}") from None
        except OSError as e:
            raise CalibrationError(f"cannot read calibration file {path}: {e}") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise CalibrationError(f"calibration file {path} is not valid JSON: {e}") from None
        if not isinstance(data, dict):
            raise CalibrationError(f"calibration file {path}: top level must be a JSON object")
        missing = [k for k in ("format_version", "method", "n_pairs", "residual_mm",
                               "residual_deg", "T_base_cam") if k not in data]
        if missing:
            raise CalibrationError(f"calibration file {path} is missing keys: {missing}")
        if data["format_version"] != FORMAT_VERSION:
            raise CalibrationError(
                f"calibration file {path} has format_version {data['format_version']!r}; "
                f"this code reads version {FORMAT_VERSION}"
            )
        try:
            return cls(
                T_base_cam=data["T_base_cam"],
                method=str(data["method"]),
                n_pairs=int(data["n_pairs"]),
                residual_mm=float(data["residual_mm"]),
                residual_deg=float(data["residual_deg"]),
                T_ee_tag=data.get("T_ee_tag"),
            )
        except CalibrationError as e:
            raise CalibrationError(f"calibration file {path}: {e}") from None
        except (TypeError, ValueError) as e:
            raise CalibrationError(f"calibration file {path}: bad value: {e}") from None


def _check_pairs(T_base_ee_list, T_cam_tag_list) -> tuple[list[np.ndarray], list[np.ndarray]]:
    A = list(T_base_ee_list)
    B = list(T_cam_tag_list)
    if len(A) != len(B):
        raise CalibrationError(
            f"got {len(A)} robot poses but {len(B)} tag poses; they must be paired"
        )
    if len(A) < 3:
        raise CalibrationError(f"need at least 3 pose pairs for hand-eye calibration, got {len(A)}")
    A = [_check_T(T, f"T_base_ee[{i}]") for i, T in enumerate(A)]
    B = [_check_T(T, f"T_cam_tag[{i}]") for i, T in enumerate(B)]
    return A, B


def check_motion_diversity(
    T_base_ee_list: Sequence[np.ndarray], min_angle_rad: float = math.radians(5.0)
) -> None:
    """Raise CalibrationError if the robot rotations cannot determine the camera.

    Hand-eye calibration needs at least two relative motions with
    substantial rotations about *non-parallel* axes. Checks all pairwise
    relative rotations ``R_i^T R_j`` (axes in the end-effector frame).
    """
    Rs = [np.asarray(T, dtype=np.float64)[:3, :3] for T in T_base_ee_list]
    axes = []
    max_angle = 0.0
    for i in range(len(Rs)):
        for j in range(i + 1, len(Rs)):
            rvec, _ = cv2.Rodrigues(Rs[i].T @ Rs[j])
            ang = float(np.linalg.norm(rvec))
            max_angle = max(max_angle, ang)
            if ang >= min_angle_rad:
                axes.append(rvec.reshape(3) / ang)
    if len(axes) < 2:
        raise CalibrationError(
            f"degenerate calibration motions: the end-effector orientation barely changes "
            f"(largest relative rotation {math.degrees(max_angle):.1f} deg, need >= "
            f"{math.degrees(min_angle_rad):.1f} deg between several poses); tilt the "
            f"end effector about different axes"
        )
    M = np.array(axes)
    ev = np.linalg.eigvalsh(M.T @ M / len(axes))  # ascending
    # ev[1] ~ mean sin^2(angle of axes from their dominant direction plane)
    if ev[1] < math.sin(math.radians(3.0)) ** 2:
        raise CalibrationError(
            "degenerate calibration motions: all relative rotations are about (nearly) the "
            "same axis, so the camera pose is not observable; rotate the end effector about "
            "at least two different axes (e.g. tilt about x and y, not only yaw)"
        )


def _mean_rotation(Rs: Iterable[np.ndarray]) -> np.ndarray:
    """Chordal L2 mean of rotations (SVD projection of the arithmetic mean)."""
    U, _, Vt = np.linalg.svd(np.mean(list(Rs), axis=0))
    D = np.diag([1.0, 1.0, np.linalg.det(U @ Vt)])
    return U @ D @ Vt


def handeye_residuals(
    T_base_cam: np.ndarray,
    T_base_ee_list: Sequence[np.ndarray],
    T_cam_tag_list: Sequence[np.ndarray],
) -> tuple[float, float, np.ndarray]:
    """Consistency of a camera pose with the data.

    Returns ``(rms_mm, rms_deg, T_ee_tag_mean)`` where the per-pair implied tag
    mount ``inv(T_base_ee[i]) @ T_base_cam @ T_cam_tag[i]`` should be constant;
    rms_mm / rms_deg are the RMS translation / rotation deviations from its mean.
    """
    Ts = [invert_T(A) @ T_base_cam @ B for A, B in zip(T_base_ee_list, T_cam_tag_list)]
    t = np.array([T[:3, 3] for T in Ts])
    t_mean = t.mean(axis=0)
    R_mean = _mean_rotation(T[:3, :3] for T in Ts)
    rms_m = float(np.sqrt(np.mean(np.sum((t - t_mean) ** 2, axis=1))))
    angs = [float(rotation_angle(R_mean, T[:3, :3], np)) for T in Ts]
    rms_rad = float(np.sqrt(np.mean(np.square(angs))))
    return rms_m * 1e3, math.degrees(rms_rad), make_T(R_mean, t_mean)


def calibrate_eye_to_hand(
    T_base_ee_list: Sequence[np.ndarray],
    T_cam_tag_list: Sequence[np.ndarray],
    method: str = "tsai",
) -> HandEyeCalibration:
    """Estimate the fixed camera pose ``T_base_cam`` from paired observations.

    Args:
        T_base_ee_list: end-effector poses in the robot base (forward kinematics).
        T_cam_tag_list: tag poses in the camera, same order (tag rigidly on the ee).
        method: "tsai" (default), "park", "horaud", "andreff" or "daniilidis".

    Raises CalibrationError for < 3 pairs, mismatched lengths, invalid
    matrices, degenerate motions (e.g. all rotations about one axis) or a
    solver failure.
    """
    if method not in _METHODS:
        raise CalibrationError(f"unknown hand-eye method {method!r}; choose from {sorted(_METHODS)}")
    A, B = _check_pairs(T_base_ee_list, T_cam_tag_list)
    check_motion_diversity(A)
    T_ee_base = [invert_T(T) for T in A]
    try:
        R, t = cv2.calibrateHandEye(
            [T[:3, :3] for T in T_ee_base],
            [T[:3, 3].reshape(3, 1) for T in T_ee_base],
            [T[:3, :3] for T in B],
            [T[:3, 3].reshape(3, 1) for T in B],
            method=_METHODS[method],
        )
    except cv2.error as e:
        raise CalibrationError(f"cv2.calibrateHandEye ({method}) failed: {e}") from None
    if R is None or not np.all(np.isfinite(R)) or not np.all(np.isfinite(t)):
        raise CalibrationError(f"cv2.calibrateHandEye ({method}) returned no finite solution")
    # Re-orthonormalise (solvers return R to ~1e-9, but be strict for saving).
    U, _, Vt = np.linalg.svd(np.asarray(R, dtype=np.float64))
    R = U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt
    T_base_cam = make_T(R, np.asarray(t, dtype=np.float64).reshape(3))
    rms_mm, rms_deg, T_ee_tag = handeye_residuals(T_base_cam, A, B)
    return HandEyeCalibration(
        T_base_cam=T_base_cam, method=method, n_pairs=len(A),
        residual_mm=rms_mm, residual_deg=rms_deg, T_ee_tag=T_ee_tag,
    )


class CalibrationRecorder:
    """Accumulates (T_base_ee, T_cam_tag) pairs; saves/loads them as .npz."""

    def __init__(self) -> None:
        self._base_ee: list[np.ndarray] = []
        self._cam_tag: list[np.ndarray] = []

    def add(self, T_base_ee: np.ndarray, T_cam_tag: np.ndarray) -> None:
        """Record one station (validated as rigid 4x4 transforms)."""
        n = len(self)
        A = _check_T(T_base_ee, f"T_base_ee[{n}]")
        B = _check_T(T_cam_tag, f"T_cam_tag[{n}]")
        self._base_ee.append(A.copy())
        self._cam_tag.append(B.copy())

    def __len__(self) -> int:
        return len(self._base_ee)

    @property
    def T_base_ee_list(self) -> list[np.ndarray]:
        return [T.copy() for T in self._base_ee]

    @property
    def T_cam_tag_list(self) -> list[np.ndarray]:
        return [T.copy() for T in self._cam_tag]

    def calibrate(self, method: str = "tsai") -> HandEyeCalibration:
        return calibrate_eye_to_hand(self._base_ee, self._cam_tag, method=method)

    def save(self, path: str | Path) -> Path:
        """Save as .npz with arrays T_base_ee (N,4,4), T_cam_tag (N,4,4)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as f:  # file handle: numpy won't append ".npz"
            np.savez(
                f,
                format=np.array(_NPZ_FORMAT_NAME),
                format_version=np.array(FORMAT_VERSION),
                T_base_ee=np.array(self._base_ee, dtype=np.float64).reshape(-1, 4, 4),
                T_cam_tag=np.array(self._cam_tag, dtype=np.float64).reshape(-1, 4, 4),
            )
        return path

    @classmethod
    def load(cls, path: str | Path) -> "CalibrationRecorder":
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise CalibrationError(f"calibration pairs file not found: {path}") from None
        except (OSError, ValueError) as e:
            raise CalibrationError(f"cannot read calibration pairs file {path}: {e}") from None
        missing = [k for k in ("format_version", "T_base_ee", "T_cam_tag") if k not in data]
        if missing:
            raise CalibrationError(f"calibration pairs file {path} is missing arrays: {missing}")
        if int(data["format_version"]) != FORMAT_VERSION:
            raise CalibrationError(
                f"calibration pairs file {path} has format_version {int(data['format_version'])}; "
                f"this code reads version {FORMAT_VERSION}"
            )
        A, B = data["T_base_ee"], data["T_cam_tag"]
        if A.ndim != 3 or A.shape[1:] != (4, 4) or A.shape != B.shape:
            raise CalibrationError(
                f"calibration pairs file {path}: T_base_ee {A.shape} and T_cam_tag {B.shape} "
                f"must both be (N, 4, 4)"
            )
        rec = cls()
        try:
            for a, b in zip(A, B):
                rec.add(a, b)
        except CalibrationError as e:
            raise CalibrationError(f"calibration pairs file {path}: {e}") from None
        return rec


def record_pairs(
    poses: Iterable[np.ndarray],
    move_to: Callable[[np.ndarray], None],
    read_T_base_ee: Callable[[], np.ndarray],
    read_T_cam_tag: Callable[[], np.ndarray | None],
    recorder: CalibrationRecorder | None = None,
) -> CalibrationRecorder:
    """Drive the robot through ``poses`` and record one pair per station.

    For each target pose: ``move_to(T_base_ee_target)`` (blocking, robot
    settled), then the *measured* ``read_T_base_ee()`` and
    ``read_T_cam_tag()`` (e.g. ``detector.detect(img, K).T_cam_tag``; return
    None when the tag is not visible and the station is skipped).
    """
    rec = recorder if recorder is not None else CalibrationRecorder()
    for T_target in poses:
        move_to(T_target)
        T_cam_tag = read_T_cam_tag()
        if T_cam_tag is None:
            continue
        rec.add(read_T_base_ee(), T_cam_tag)
    return rec


def suggest_calibration_poses(
    n: int,
    center_xyz: Sequence[float],
    radius_m: float,
    max_tilt_rad: float,
    seed: int = 0,
    R_nominal: np.ndarray | None = None,
    n_candidates: int = 2000,
) -> list[np.ndarray]:
    """Diverse, well-conditioned end-effector poses ``T_base_ee`` to visit.

    Positions are within a ball of ``radius_m`` around ``center_xyz`` (base
    frame, metres). Orientations are ``R_nominal @ exp(w)`` with ``|w| <=
    max_tilt_rad`` (rotation in the end-effector frame, about varied axes),
    where ``R_nominal`` defaults to the Franka "gripper pointing down" pose
    ``diag(1, -1, -1)``; choose it so the mounted tag faces the camera.
    The ``n`` poses are chosen from random candidates by farthest-point
    sampling on rotation (then position) distance, so that relative motions
    are large and about different axes. Deterministic for a given ``seed``.
    """
    if n < 3:
        raise CalibrationError(f"need n >= 3 calibration poses, got {n}")
    if not (0.0 < max_tilt_rad <= math.pi / 2):
        raise CalibrationError(f"max_tilt_rad must be in (0, pi/2], got {max_tilt_rad}")
    if radius_m < 0:
        raise CalibrationError(f"radius_m must be >= 0, got {radius_m}")
    c = np.asarray(center_xyz, dtype=np.float64).reshape(3)
    R0 = np.diag([1.0, -1.0, -1.0]) if R_nominal is None else np.asarray(R_nominal, np.float64)
    if not is_rotation(R0):
        raise CalibrationError("R_nominal must be a 3x3 rotation")
    rng = np.random.default_rng(seed)
    m = max(n_candidates, 10 * n)
    axes = rng.normal(size=(m, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    # bias toward large tilts: angles in [0.5, 1] * max_tilt
    ang = max_tilt_rad * np.sqrt(rng.uniform(0.25, 1.0, size=m))
    w = axes * ang[:, None]
    p = rng.normal(size=(m, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    p *= radius_m * np.cbrt(rng.uniform(0.0, 1.0, size=m))[:, None]
    Rs = np.array([R0 @ rotvec_to_R(wi) for wi in w])

    def dist(i: np.ndarray, j: int) -> np.ndarray:
        # rotation distance (rad) plus scaled position distance as tie-break
        c_ = (np.einsum("kab,ab->k", Rs[i], Rs[j]) - 1.0) / 2.0
        d_rot = np.arccos(np.clip(c_, -1.0, 1.0))
        d_pos = np.linalg.norm(p[i] - p[j], axis=1) / max(radius_m, 1e-9)
        return d_rot + 0.1 * max_tilt_rad * d_pos

    idx = np.arange(m)
    chosen = [int(np.argmin(ang))]  # start near the nominal orientation
    dmin = dist(idx, chosen[0])
    while len(chosen) < n:
        k = int(np.argmax(dmin))
        chosen.append(k)
        dmin = np.minimum(dmin, dist(idx, k))
    poses = [make_T(Rs[k], c + p[k]) for k in chosen]
    check_motion_diversity(poses)
    return poses
