"""Tests for pushjax.real.perception on synthetic renders (no MuJoCo)."""

import cv2
import numpy as np
import pytest

from pushjax.real.perception import (
    AprilTagDetector,
    CameraIntrinsics,
    PerceptionError,
    draw_tag_texture,
    object_pose_in_base,
    planar_pose,
    write_tag_texture_png,
)
from pushjax.real.transforms import (
    invert_T,
    make_T,
    rot_x,
    rot_y,
    rot_z,
    rotation_angle_deg,
    rvec_tvec_from_T,
    T_from_rvec_tvec,
    yaw_from_T,
)

TAG_SIZE = 0.08  # m, black square edge
TAG_PX = 400
MARGIN_PX = 50
TAG_ID = 7
INTR = CameraIntrinsics.from_fovy(45.0, 640, 480)
R_FACING = np.diag([1.0, -1.0, -1.0])  # upright tag facing the camera


def render_tag(T_cam_tag, intr=INTR, tag_id=TAG_ID, supersample=4, background=128):
    """Render the tag texture into a camera image with a known pose.

    Texture pixel (u, v) maps to tag-plane point x = (u - c) * m, y = -(v - c) * m
    (m metres per texture pixel, c the texture centre), so the homography is
    H = K [r1 r2 t] A. Rendered at `supersample`x and area-downsampled to
    mimic a camera's pixel integration.
    """
    tex = draw_tag_texture(tag_id, TAG_PX, margin_px=MARGIN_PX)
    m = TAG_SIZE / TAG_PX
    c = (tex.shape[0] - 1) / 2.0
    A = np.array([[m, 0.0, -c * m], [0.0, -m, c * m], [0.0, 0.0, 1.0]])
    ss = supersample
    K = intr.K.copy()
    K[0, 0] *= ss
    K[1, 1] *= ss
    K[0, 2] = ss * (K[0, 2] + 0.5) - 0.5
    K[1, 2] = ss * (K[1, 2] + 0.5) - 0.5
    R, t = T_cam_tag[:3, :3], T_cam_tag[:3, 3]
    H = K @ np.column_stack([R[:, 0], R[:, 1], t]) @ A
    big = cv2.warpPerspective(
        tex, H, (intr.width * ss, intr.height * ss), flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT, borderValue=background,
    )
    return cv2.resize(big, (intr.width, intr.height), interpolation=cv2.INTER_AREA)


def _pose(ax_deg, ay_deg, az_deg, p):
    R = R_FACING @ rot_x(np.radians(ax_deg)) @ rot_y(np.radians(ay_deg)) @ rot_z(np.radians(az_deg))
    return make_T(R, p)


POSES = [
    _pose(0, 0, 0, (0.0, 0.0, 0.5)),
    _pose(25, 10, 30, (0.05, -0.03, 0.5)),
    _pose(-30, 20, -60, (-0.08, 0.05, 0.55)),
    _pose(10, -35, 100, (0.10, 0.08, 0.45)),
]


def test_intrinsics_from_fovy():
    intr = CameraIntrinsics.from_fovy(90.0, 640, 480)
    assert intr.fy == pytest.approx(240.0)
    assert intr.fx == intr.fy
    assert (intr.cx, intr.cy) == (319.5, 239.5)
    assert intr.K.shape == (3, 3) and intr.K[2, 2] == 1.0


@pytest.mark.parametrize("T_true", POSES)
def test_detect_recovers_pose(T_true):
    det = AprilTagDetector(TAG_SIZE, tag_id=TAG_ID).detect(render_tag(T_true), INTR)
    assert det is not None and det.tag_id == TAG_ID
    assert np.linalg.norm(det.T_cam_tag[:3, 3] - T_true[:3, 3]) < 2e-3
    assert rotation_angle_deg(det.T_cam_tag, T_true) < 1.0
    assert det.corners_px.shape == (4, 2)
    assert det.reprojection_error_px < 0.5


def test_detect_with_image_noise_and_color_input():
    T_true = POSES[1]
    gray = render_tag(T_true).astype(np.float64)
    rng = np.random.default_rng(0)
    noisy = np.clip(gray + rng.normal(0.0, 4.0, gray.shape), 0, 255).astype(np.uint8)
    bgr = cv2.cvtColor(noisy, cv2.COLOR_GRAY2BGR)
    det = AprilTagDetector(TAG_SIZE).detect(bgr, INTR)
    assert det is not None
    assert np.linalg.norm(det.T_cam_tag[:3, 3] - T_true[:3, 3]) < 2e-3
    assert rotation_angle_deg(det.T_cam_tag, T_true) < 1.0


def test_tag_frame_convention_upright_facing_camera():
    det = AprilTagDetector(TAG_SIZE).detect(render_tag(POSES[0]), INTR)
    # x right, y up on the printed tag, z toward the viewer.
    np.testing.assert_allclose(det.T_cam_tag[:3, :3], R_FACING, atol=2e-3)
    # corners: top-left, top-right, bottom-right, bottom-left in the image
    tl, tr, br, bl = det.corners_px
    assert tl[0] < tr[0] and bl[0] < br[0] and tl[1] < bl[1] and tr[1] < br[1]


def test_blank_image_returns_none():
    assert AprilTagDetector(TAG_SIZE).detect(np.full((480, 640), 200, np.uint8), INTR) is None


def test_other_tag_id_returns_none():
    assert AprilTagDetector(TAG_SIZE, tag_id=TAG_ID + 1).detect(render_tag(POSES[1]), INTR) is None


@pytest.mark.parametrize(
    "image",
    [
        None,
        np.zeros((480, 640), np.float32),
        np.zeros((480, 640, 4), np.uint8),
        np.zeros((240, 320), np.uint8),  # does not match intrinsics
        [[0, 1], [2, 3]],
    ],
)
def test_bad_image_raises(image):
    with pytest.raises(PerceptionError):
        AprilTagDetector(TAG_SIZE).detect(image, INTR)


def test_tag_texture_and_png(tmp_path):
    tex = draw_tag_texture(3, 80, margin_px=10)
    assert tex.dtype == np.uint8 and tex.shape == (100, 100)
    assert np.all(tex[:10] == 255) and np.all(tex[10, 10:90] == 0)
    path = write_tag_texture_png(tmp_path / "tag3.png", 3, px=80, margin_px=10)
    np.testing.assert_array_equal(cv2.imread(str(path), cv2.IMREAD_GRAYSCALE), tex)
    with pytest.raises(PerceptionError):
        draw_tag_texture(10_000, 80)


def test_object_pose_in_base_and_planar_pose():
    T_base_cam = make_T(rot_z(0.3) @ rot_x(2.5), (0.8, -0.1, 0.9))
    T_base_obj_true = make_T(rot_z(1.1), (0.55, 0.12, 0.03))
    T_tag_obj = make_T(rot_x(0.2), (0.0, 0.0, -0.03))
    T_cam_tag = invert_T(T_base_cam) @ T_base_obj_true @ invert_T(T_tag_obj)
    T = object_pose_in_base(T_base_cam, T_cam_tag, T_tag_obj)
    np.testing.assert_allclose(T, T_base_obj_true, atol=1e-12)
    x, y, yaw = planar_pose(T)
    assert (x, y, yaw) == pytest.approx((0.55, 0.12, 1.1))


def test_transform_helpers_roundtrip():
    T = make_T(rot_z(0.4) @ rot_y(-0.7), (0.1, 0.2, 0.3))
    np.testing.assert_allclose(invert_T(T) @ T, np.eye(4), atol=1e-12)
    rvec, tvec = rvec_tvec_from_T(T)
    np.testing.assert_allclose(T_from_rvec_tvec(rvec, tvec), T, atol=1e-12)
    assert rotation_angle_deg(rot_z(0.0), rot_z(np.radians(30))) == pytest.approx(30.0)
    assert yaw_from_T(make_T(rot_z(-2.0), (0, 0, 0))) == pytest.approx(-2.0)


@pytest.mark.parametrize("k1", [0.0, -0.3])
def test_planar_estimate_removes_lens_distortion(k1):
    """The planar estimate intersects camera rays with the tag's plane; with a distorted lens the
    rays must come from undistorted pixels (a -0.3 k1 put the object 12 mm off before)."""
    import cv2

    from pushjax.real.pose_source import ObjectTag, TagPoseEstimator
    from pushjax.real.perception import CameraIntrinsics, tag_object_points
    intr = CameraIntrinsics(600.0, 600.0, 319.5, 239.5, 640, 480, (k1, 0.0, 0.0, 0.0, 0.0))
    T_base_cam = np.eye(4)
    T_base_cam[:3, :3] = np.diag([1.0, -1.0, -1.0])            # looking straight down
    T_base_cam[:3, 3] = [0.55, 0.05, 0.8]
    x, y, yaw, h = 0.70, 0.20, 0.30, 0.04                         # tag on top of the object, facing up
    T_base_tag = np.eye(4)
    T_base_tag[:3, :3] = [[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]]
    T_base_tag[:3, 3] = [x, y, h]
    tag = ObjectTag(3, 0.03, np.eye(4), center_height_m=h)
    T_cam_tag = np.linalg.inv(T_base_cam) @ T_base_tag
    pts = tag_object_points(tag.size_m)
    rvec, _ = cv2.Rodrigues(T_cam_tag[:3, :3])
    corners, _ = cv2.projectPoints(pts, rvec, T_cam_tag[:3, 3], intr.K, intr.dist_coeffs)
    est = TagPoseEstimator(T_base_cam, intr, [tag], roi_px=None)
    est._detect = lambda image, intr_, offset=(0, 0): [(3, T_cam_tag, corners.reshape(4, 2))]
    pose = est.estimate(np.zeros((480, 640), np.uint8), 0.0)
    assert np.linalg.norm(pose.xy - [x, y]) < 2e-4
    assert abs(pose.yaw - yaw) < 2e-3


@pytest.mark.parametrize("tags, expect", [
    ([{"tag_id": 1, "size_m": 0.03, "T_tag_object": (2 * np.eye(4)).tolist(), "center_height_m": 0.04}],
     "T_tag_object"),                                                     # not rigid
    ([{"tag_id": 1, "size_m": 0.03, "T_tag_object": np.eye(4).tolist()}] * 2, "tag id 1 twice"),
    ([{"tag_id": 1, "size_m": 0.0, "T_tag_object": np.eye(4).tolist()}], "size_m > 0"),
    ([], "lists no tags"),
])
def test_object_tag_file_is_checked(tmp_path, tags, expect):
    import json

    from pushjax.real.pose_source import load_object_tags
    f = tmp_path / "tags.json"
    f.write_text(json.dumps(tags))
    with pytest.raises(PerceptionError, match=expect):
        load_object_tags(f)
