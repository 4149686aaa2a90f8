"""Tests for pushjax.real.handeye (eye-to-hand, synthetic data)."""

import json

import numpy as np
import pytest

from pushjax.real.handeye import (
    CalibrationError,
    CalibrationRecorder,
    HandEyeCalibration,
    calibrate_eye_to_hand,
    record_pairs,
    suggest_calibration_poses,
)
from pushjax.real.transforms import (
    invert_T,
    make_T,
    rot_x,
    rot_z,
    rotation_angle_deg,
    rotvec_to_R,
)

# Ground truth: camera ~1 m in front of the robot looking back at it; tag on the flange.
T_BASE_CAM = make_T(rot_z(np.radians(-90)) @ rot_x(np.radians(-120)), (1.2, 0.1, 0.7))
T_EE_TAG = make_T(rot_x(np.radians(-90)) @ rot_z(0.3), (0.0, 0.05, 0.04))
CENTER = (0.5, 0.0, 0.4)


def _synthetic(n=12, noise_mm=0.0, noise_deg=0.0, seed=1):
    poses = suggest_calibration_poses(n, CENTER, radius_m=0.15, max_tilt_rad=0.6, seed=seed)
    rng = np.random.default_rng(seed)
    cam_tag = []
    for T_base_ee in poses:
        T = invert_T(T_BASE_CAM) @ T_base_ee @ T_EE_TAG
        if noise_mm or noise_deg:
            w = rng.normal(size=3)
            w *= np.radians(noise_deg) / np.linalg.norm(w)
            dt = rng.normal(size=3)
            dt *= noise_mm * 1e-3 / np.linalg.norm(dt)
            T = T @ make_T(rotvec_to_R(w), dt)
        cam_tag.append(T)
    return poses, cam_tag


def _errors(T_est, T_true):
    return np.linalg.norm(T_est[:3, 3] - T_true[:3, 3]) * 1e3, rotation_angle_deg(T_est, T_true)


def test_exact_data_recovers_camera_pose():
    calib = calibrate_eye_to_hand(*_synthetic(12))
    err_mm, err_deg = _errors(calib.T_base_cam, T_BASE_CAM)
    assert err_mm < 1.0 and err_deg < 0.1
    assert calib.n_pairs == 12 and calib.method == "tsai"
    assert calib.residual_mm < 1e-3 and calib.residual_deg < 1e-4
    np.testing.assert_allclose(calib.T_ee_tag, T_EE_TAG, atol=1e-6)


def test_noisy_data_recovers_camera_pose():
    calib = calibrate_eye_to_hand(*_synthetic(15, noise_mm=0.5, noise_deg=0.1, seed=3))
    err_mm, err_deg = _errors(calib.T_base_cam, T_BASE_CAM)
    assert err_mm < 5.0 and err_deg < 0.5
    assert 0.05 < calib.residual_mm < 5.0 and 0.01 < calib.residual_deg < 1.0


def test_fewer_than_three_pairs_raises():
    poses, cam_tag = _synthetic(3)
    with pytest.raises(CalibrationError, match="at least 3"):
        calibrate_eye_to_hand(poses[:2], cam_tag[:2])


def test_mismatched_lengths_raise():
    poses, cam_tag = _synthetic(5)
    with pytest.raises(CalibrationError, match="paired"):
        calibrate_eye_to_hand(poses, cam_tag[:4])


def test_rotations_about_one_axis_are_degenerate():
    poses = [make_T(np.diag([1.0, -1, -1]) @ rot_z(a), (0.5 + 0.05 * a, 0.1 * a, 0.4))
             for a in np.linspace(-1.0, 1.0, 8)]
    cam_tag = [invert_T(T_BASE_CAM) @ T @ T_EE_TAG for T in poses]
    with pytest.raises(CalibrationError, match="same axis"):
        calibrate_eye_to_hand(poses, cam_tag)


def test_pure_translations_are_degenerate():
    poses = [make_T(np.eye(3), (0.4 + 0.05 * i, 0.02 * i, 0.3)) for i in range(6)]
    cam_tag = [invert_T(T_BASE_CAM) @ T @ T_EE_TAG for T in poses]
    with pytest.raises(CalibrationError, match="barely changes"):
        calibrate_eye_to_hand(poses, cam_tag)


def test_save_load_roundtrip(tmp_path):
    calib = calibrate_eye_to_hand(*_synthetic(10))
    path = calib.save(tmp_path / "handeye.json")
    data = json.loads(path.read_text())
    assert data["format_version"] == 1 and len(data["T_base_cam"]) == 4
    loaded = HandEyeCalibration.load(path)
    np.testing.assert_array_equal(loaded.T_base_cam, calib.T_base_cam)
    np.testing.assert_array_equal(loaded.T_ee_tag, calib.T_ee_tag)
    assert (loaded.method, loaded.n_pairs) == (calib.method, calib.n_pairs)
    assert loaded.residual_mm == calib.residual_mm


def _good_dict():
    return HandEyeCalibration(T_base_cam=T_BASE_CAM, n_pairs=10, residual_mm=0.1,
                              residual_deg=0.01).to_dict()


@pytest.mark.parametrize(
    "content, match",
    [
        ("{not json", "not valid JSON"),
        ("[1, 2]", "JSON object"),
        (json.dumps({k: v for k, v in _good_dict().items() if k != "T_base_cam"}), "missing keys"),
        (json.dumps({**_good_dict(), "format_version": 99}), "format_version"),
        (json.dumps({**_good_dict(), "T_base_cam": [[2, 0, 0, 0], [0, 1, 0, 0],
                                                    [0, 0, 1, 0], [0, 0, 0, 1]]}), "orthonormal"),
        (json.dumps({**_good_dict(), "T_base_cam": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}), "4x4"),
    ],
)
def test_malformed_file_raises(tmp_path, content, match):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(CalibrationError, match=match) as exc:
        HandEyeCalibration.load(path)
    assert "bad.json" in str(exc.value)


def test_missing_file_raises(tmp_path):
    with pytest.raises(CalibrationError, match="not found"):
        HandEyeCalibration.load(tmp_path / "nope.json")


def test_recorder_npz_roundtrip_and_calibrate(tmp_path):
    poses, cam_tag = _synthetic(8)
    rec = CalibrationRecorder()
    for a, b in zip(poses, cam_tag):
        rec.add(a, b)
    path = rec.save(tmp_path / "pairs.npz")
    loaded = CalibrationRecorder.load(path)
    assert len(loaded) == 8
    np.testing.assert_array_equal(np.array(loaded.T_cam_tag_list), np.array(cam_tag))
    err_mm, err_deg = _errors(loaded.calibrate().T_base_cam, T_BASE_CAM)
    assert err_mm < 1.0 and err_deg < 0.1
    with pytest.raises(CalibrationError, match="not found"):
        CalibrationRecorder.load(tmp_path / "missing.npz")


def test_record_pairs_skips_unseen_tag():
    poses, _ = _synthetic(6)
    state = {}
    seen = iter([True, False, True, True, True, True])

    def move_to(T):
        state["T"] = T

    def read_tag():
        return invert_T(T_BASE_CAM) @ state["T"] @ T_EE_TAG if next(seen) else None

    rec = record_pairs(poses, move_to, lambda: state["T"], read_tag)
    assert len(rec) == 5


def test_suggested_poses_are_diverse_and_deterministic():
    a = suggest_calibration_poses(12, CENTER, 0.15, 0.6, seed=4)
    b = suggest_calibration_poses(12, CENTER, 0.15, 0.6, seed=4)
    np.testing.assert_array_equal(np.array(a), np.array(b))
    R0 = np.diag([1.0, -1, -1])
    for T in a:
        assert np.linalg.norm(T[:3, 3] - CENTER) <= 0.15 + 1e-9
        assert rotation_angle_deg(T, R0) <= np.degrees(0.6) + 1e-6
    # pairwise rotations are well separated
    dmin = min(rotation_angle_deg(a[i], a[j]) for i in range(12) for j in range(i + 1, 12))
    assert dmin > 10.0
