"""Object poses for the deployment loop: from camera images of AprilTags, or ground truth.

``PoseSource.get() -> ObjectPose | None``: the latest object pose with its capture
timestamp (seconds on the loop's clock), or ``None`` when a frame arrived but no object
tag was found in it (a lost tag). A camera that gives no frame or an unreadable image
raises ``PerceptionError``.

**From images** (``TagPoseEstimator``): AprilTag 36h11 detection
(``pushjax.real.perception.AprilTagDetector``), the camera pose ``T_base_cam`` from
hand-eye calibration and, per tag, a fixed ``T_tag_object`` (how the tag is mounted on
the object: the object's CoM frame in the tag frame). Several tags may be mounted (top
face and sides, so one stays visible while the hand covers the top during a push).

With ``planar=True`` (default) the object is known to stand upright on the table: each tag
corner lies at a known height above the table, so its position is the intersection of its
camera ray with that horizontal plane (the centre: the ray through the intersection of the
corner diagonals); the yaw comes from the tag's horizontal x edges. PnP's rotation, which
flips for small oblique tags (IPPE ambiguity: seen as 1.8 rad yaw errors), is not used. The PnP depth of
a tag tens of pixels wide is its least accurate component (1-2 cm at 0.6 m in the rendered
scene); the plane constraint brings the position to ~1 mm.

A tracking window (``roi_px``) around the last detection makes detection ~3x cheaper; the
full frame is searched when the window finds nothing.
"""
from __future__ import annotations

import json
import math
import pathlib
import time
from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from pushjax.real.perception import AprilTagDetector, CameraIntrinsics, PerceptionError, tag_object_points
from pushjax.real.transforms import invert_T


@dataclass(frozen=True)
class ObjectPose:
    xy: np.ndarray            # (2,) object CoM in the base frame, m
    yaw: float                # rad, base frame
    timestamp: float          # s, capture time on the loop's clock
    tag_ids: tuple = ()       # tags that contributed
    compute_s: float = 0.0    # time spent estimating it (detection + geometry)


class PoseSource(Protocol):
    def get(self) -> ObjectPose | None: ...


@dataclass(frozen=True)
class ObjectTag:
    """One tag mounted on the object. The object frame's axes must be those of the object's
    body in the training scene (its MJCF): the estimated yaw is that frame's x axis, which
    policies trained with ``observe_object_yaw`` read (a rotated mount is a constant yaw error)."""

    tag_id: int
    size_m: float                     # black-square edge, m
    T_tag_object: np.ndarray          # object CoM frame in the tag frame
    center_height_m: float | None = None   # tag centre above the table (planar mode)


def load_object_tags(path: str | pathlib.Path) -> list[ObjectTag]:
    """Read a JSON list of ``{"tag_id", "size_m", "T_tag_object" (4x4), "center_height_m"}``."""
    from pushjax.real.handeye import CalibrationError, _check_T  # noqa: PLC0415

    path = pathlib.Path(path)
    try:
        data = json.loads(path.read_text())
        tags = []
        for t in data:
            T = _check_T(t["T_tag_object"], f"tag {t['tag_id']}'s T_tag_object")  # rigid, or CalibrationError
            height = None if t.get("center_height_m") is None else float(t["center_height_m"])
            tags.append(ObjectTag(int(t["tag_id"]), float(t["size_m"]), T, height))
    except FileNotFoundError:
        raise PerceptionError(f"object tag file not found: {path}") from None
    except (OSError, ValueError, KeyError, TypeError, CalibrationError) as exc:
        raise PerceptionError(f"object tag file {path} is malformed: {exc}") from None
    ids = [t.tag_id for t in tags]
    if not tags:
        raise PerceptionError(f"object tag file {path} lists no tags")
    if len(set(ids)) != len(ids):
        raise PerceptionError(f"object tag file {path} lists tag id {max(ids, key=ids.count)} twice")
    for t in tags:
        if not (np.isfinite(t.size_m) and t.size_m > 0) or (t.center_height_m is not None
                                                             and not np.isfinite(t.center_height_m)):
            raise PerceptionError(f"object tag file {path}: tag {t.tag_id} needs size_m > 0 and a finite "
                                  "center_height_m")
    return tags


class TagPoseEstimator:
    """Image -> object pose in the base frame (see the module docstring)."""

    def __init__(self, T_base_cam: np.ndarray, intrinsics: CameraIntrinsics, tags: list[ObjectTag],
                 family: str = "36h11", planar: bool = True, table_z_m: float = 0.0, roi_px: int | None = 180,
                 max_reprojection_px: float = 2.0, refine_edges: bool = True):
        if not tags:
            raise PerceptionError("at least one object tag is needed")
        self.T_base_cam = np.asarray(T_base_cam, float)
        self.intr = intrinsics
        self.tags = {t.tag_id: t for t in tags}
        if planar and any(t.center_height_m is None for t in tags):
            raise PerceptionError("planar pose estimation needs center_height_m for every object tag")
        self.planar = planar
        self.table_z = float(table_z_m)
        self.roi_px = roi_px
        self.max_reproj = max_reprojection_px
        # One detection pass for all tags with a unit-size detector: a tag's pose for its
        # real size has the same rotation and a translation scaled by the size.
        self._detector = AprilTagDetector(1.0, family=family, refine_edges=refine_edges)
        self._last_center: np.ndarray | None = None
        self._Kinv = np.linalg.inv(intrinsics.K)
        self.last_compute_s = 0.0

    def _detect(self, image: np.ndarray, intr: CameraIntrinsics, offset=(0, 0)):
        out = []
        for d in self._detector.detect_all(image, intr):
            t = self.tags.get(d.tag_id)
            if t is None or d.reprojection_error_px > self.max_reproj:
                continue
            T = d.T_cam_tag.copy()
            T[:3, 3] *= t.size_m
            out.append((d.tag_id, T, d.corners_px + np.asarray(offset, float)))
        return out

    def _roi(self, image):
        if self.roi_px is None or self._last_center is None:
            return None
        h, w = image.shape[:2]
        half = self.roi_px // 2
        cx, cy = self._last_center
        x0 = int(min(max(cx - half, 0), max(w - self.roi_px, 0)))
        y0 = int(min(max(cy - half, 0), max(h - self.roi_px, 0)))
        x1, y1 = min(x0 + self.roi_px, w), min(y0 + self.roi_px, h)
        sub = np.ascontiguousarray(image[y0:y1, x0:x1])
        i = self.intr
        sub_intr = CameraIntrinsics(i.fx, i.fy, i.cx - x0, i.cy - y0, x1 - x0, y1 - y0, i.dist)
        return sub, sub_intr, (x0, y0)

    def _normalized(self, uv_px: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) -> undistorted normalized image coordinates (N, 2): ``K^-1 [u v 1]``
        with the lens distortion (``CameraIntrinsics.dist``) removed, so that each is the
        direction of a straight camera ray (a pinhole render has no distortion: ``K^-1`` only)."""
        uv_px = np.asarray(uv_px, np.float64).reshape(-1, 2)
        if not np.any(self.intr.dist_coeffs):
            return (np.column_stack([uv_px, np.ones(len(uv_px))]) @ self._Kinv.T)[:, :2]
        import cv2  # noqa: PLC0415 (perception already needs it; only a distorted lens here)
        return cv2.undistortPoints(uv_px.reshape(-1, 1, 2), self.intr.K, self.intr.dist_coeffs).reshape(-1, 2)

    @staticmethod
    def _ray_plane(n_xy, z, R_bc, t_bc):
        """Point where the camera ray through the normalized image point ``n_xy`` meets the
        plane ``z`` (base frame), or None when the ray misses it."""
        ray = R_bc @ np.array([n_xy[0], n_xy[1], 1.0])
        if abs(ray[2]) < 1e-9:
            return None
        s = (z - t_bc[2]) / ray[2]
        return None if s <= 0 else t_bc + s * ray

    @staticmethod
    def _center_px(c: np.ndarray) -> np.ndarray:
        """Intersection of the diagonals (the projection of the tag centre; in undistorted
        coordinates, where straight lines stay straight)."""
        p1, p3, p2, p4 = c[0], c[2], c[1], c[3]
        A = np.column_stack([p3 - p1, p2 - p4])
        s = np.linalg.solve(A, p2 - p1)[0]
        return p1 + s * (p3 - p1)

    def estimate(self, image: np.ndarray, timestamp: float) -> ObjectPose | None:
        t0 = time.perf_counter()
        try:
            return self._estimate(image, timestamp, t0)
        finally:
            self.last_compute_s = time.perf_counter() - t0

    def _estimate(self, image: np.ndarray, timestamp: float, t0: float) -> ObjectPose | None:
        found = []
        roi = self._roi(image) if isinstance(image, np.ndarray) and image.ndim >= 2 else None
        if roi is not None:
            found = self._detect(roi[0], roi[1], roi[2])
        if not found:
            found = self._detect(image, self.intr)
        if not found:
            self._last_center = None
            return None
        R_bc, t_bc = self.T_base_cam[:3, :3], self.T_base_cam[:3, 3]
        xs, ws, yaws, ids = [], [], [], []
        for tag_id, T_cam_tag, corners in found:
            tag = self.tags[tag_id]
            T_base_obj = self.T_base_cam @ T_cam_tag @ tag.T_tag_object
            R = T_base_obj[:3, :3]
            yaw = math.atan2(R[1, 0], R[0, 0])
            if self.planar:
                # Each corner's height above the table is known for an upright object (it does
                # not depend on the yaw): intersect its camera ray with that plane. The tag's x
                # edge then gives the yaw and the diagonal intersection the centre; PnP's
                # rotation (ambiguous for small, oblique tags) is not used.
                R_ot = invert_T(tag.T_tag_object)[:3, :3]
                h = self.table_z + tag.center_height_m
                pts_tag = tag_object_points(tag.size_m)
                n = self._normalized(corners)
                P = []
                for n_xy, pt in zip(n, pts_tag):
                    P.append(self._ray_plane(n_xy, h + float((R_ot @ pt)[2]), R_bc, t_bc))
                p_tag = self._ray_plane(self._center_px(n), h, R_bc, t_bc)
                if p_tag is None or any(v is None for v in P):
                    continue
                ex = (P[1] - P[0]) + (P[2] - P[3])            # tag +x edges, base frame
                ex_obj = R_ot[:, 0]                           # tag +x in the object frame (horizontal)
                yaw = math.atan2(ex[1], ex[0]) - math.atan2(ex_obj[1], ex_obj[0])
                yaw = math.atan2(math.sin(yaw), math.cos(yaw))
                # object CoM = tag centre - (tag centre in the object frame), rotated by the yaw
                p_ot = invert_T(tag.T_tag_object)[:3, 3]
                cy, sy = math.cos(yaw), math.sin(yaw)
                xy = p_tag[:2] - np.array([cy * p_ot[0] - sy * p_ot[1], sy * p_ot[0] + cy * p_ot[1]])
            else:
                xy = T_base_obj[:2, 3]
            area = abs(float(np.cross(corners[2] - corners[0], corners[3] - corners[1]))) / 2
            xs.append(xy)
            ws.append(area)
            yaws.append(yaw)
            ids.append(tag_id)
        if not xs:
            self._last_center = None
            return None
        w = np.asarray(ws) / np.sum(ws)
        xy = np.sum(np.asarray(xs) * w[:, None], axis=0)
        k = int(np.argmax(ws))
        self._last_center = np.mean(np.concatenate([c for _, _, c in found]), axis=0)
        return ObjectPose(xy=xy, yaw=yaws[k], timestamp=timestamp, tag_ids=tuple(ids),
                          compute_s=time.perf_counter() - t0)


# --- cameras ---------------------------------------------------------------------------

class Camera(Protocol):
    intrinsics: CameraIntrinsics

    def read(self) -> tuple[np.ndarray, float]:
        """(image, capture timestamp on the loop's clock). Raises PerceptionError."""


class SimCamera:
    """A MuJoCo camera rendering the simulated robot's scene (``MUJOCO_GL=osmesa`` on CPU)."""

    def __init__(self, model, data, camera: str, intrinsics: CameraIntrinsics, clock: Callable[[], float]):
        import mujoco
        self._mujoco = mujoco
        self.data = data
        self.camera = camera
        self.intrinsics = intrinsics
        self.clock = clock
        try:
            self._renderer = mujoco.Renderer(model, intrinsics.height, intrinsics.width)
        except Exception as exc:
            raise PerceptionError(f"cannot create an offscreen renderer ({exc}); on a CPU machine install "
                                  "libosmesa6 and set MUJOCO_GL=osmesa") from None
        # Reflections and shadows cost most of the CPU render time and add nothing to the tags.
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self.render_s = 0.0

    def read(self) -> tuple[np.ndarray, float]:
        t0 = time.perf_counter()
        self._renderer.update_scene(self.data, camera=self.camera)
        img = self._renderer.render()
        self.render_s = time.perf_counter() - t0
        return img, self.clock()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class OpenCVCamera:
    """A USB/V4L camera through ``cv2.VideoCapture`` (not tested with hardware here)."""

    def __init__(self, index: int | str, intrinsics: CameraIntrinsics, clock: Callable[[], float] = time.monotonic):
        import cv2
        self._cap = cv2.VideoCapture(index)
        if not self._cap.isOpened():
            raise PerceptionError(f"no camera at {index!r} (cv2.VideoCapture could not open it)")
        self._cap.set(cv2.CAP_PROP_FRAME_WIDTH, intrinsics.width)
        self._cap.set(cv2.CAP_PROP_FRAME_HEIGHT, intrinsics.height)
        # Keep one frame queued, not V4L2's usual four: a 30 fps camera read at 20 Hz would
        # otherwise hand out frames 100+ ms old, stamped at read time (the pose-age check could
        # not see it). Not every backend honours it.
        self._cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)
        self.intrinsics = intrinsics
        self.clock = clock
        self.index = index

    def read(self) -> tuple[np.ndarray, float]:
        ok, img = self._cap.read()
        t = self.clock()
        if not ok or img is None:
            raise PerceptionError(f"camera {self.index!r} returned no frame")
        return img, t

    def close(self) -> None:
        self._cap.release()


def load_intrinsics(path: str | pathlib.Path) -> CameraIntrinsics:
    """JSON ``{"fx", "fy", "cx", "cy", "width", "height", "dist": [...]}``."""
    path = pathlib.Path(path)
    try:
        d = json.loads(path.read_text())
        return CameraIntrinsics(float(d["fx"]), float(d["fy"]), float(d["cx"]), float(d["cy"]),
                                int(d["width"]), int(d["height"]), tuple(d.get("dist", (0, 0, 0, 0, 0))))
    except FileNotFoundError:
        raise PerceptionError(f"camera intrinsics file not found: {path}") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise PerceptionError(f"camera intrinsics file {path} is malformed: {exc}") from None


class CameraPoseSource:
    """Camera frames -> ``TagPoseEstimator`` -> object poses."""

    def __init__(self, camera: Camera, estimator: TagPoseEstimator):
        self.camera = camera
        self.estimator = estimator
        self.last_image = None

    def get(self) -> ObjectPose | None:
        img, t = self.camera.read()
        if not isinstance(img, np.ndarray) or img.dtype != np.uint8 or img.ndim not in (2, 3):
            raise PerceptionError(f"unreadable camera image ({type(img).__name__})")
        self.last_image = img
        return self.estimator.estimate(img, t)

    @property
    def last_compute_s(self) -> float:
        """Pose-estimation time of the last frame (excludes capture/rendering)."""
        return self.estimator.last_compute_s


class GroundTruthPoseSource:
    """The simulator's true object pose (debugging, and the no-camera baseline)."""

    def __init__(self, sim, clock: Callable[[], float]):
        self.sim = sim
        self.clock = clock

    last_compute_s = 0.0

    def get(self) -> ObjectPose:
        return ObjectPose(xy=self.sim.object_xy(), yaw=self.sim.object_yaw(), timestamp=self.clock())


# --- the target, from a tag lying on the table ----------------------------------------------

def locate_target_tag(camera: Camera, T_base_cam: np.ndarray, tag_id: int, size_m: float, *,
                      table_z_m: float = 0.0, tag_thickness_m: float = 0.0005, frames: int = 5) -> np.ndarray:
    """Centre (2,) m, base frame, of a printed AprilTag lying flat on the table: the target.

    The tag's centre is where the camera ray through its image centre meets the table plane
    raised by the tag's thickness (the planar estimate the object tags use); the mean over up
    to ``frames`` images in which the tag is seen. Raises PerceptionError if it is never seen."""
    tag = ObjectTag(int(tag_id), float(size_m), np.eye(4), center_height_m=float(tag_thickness_m))
    est = TagPoseEstimator(T_base_cam, camera.intrinsics, [tag], table_z_m=table_z_m, roi_px=None,
                           refine_edges=False)
    seen = []
    for _ in range(max(1, int(frames))):
        image, stamp = camera.read()
        pose = est.estimate(image, stamp)
        if pose is not None:
            seen.append(pose.xy)
    if not seen:
        raise PerceptionError(f"target tag {tag_id} ({size_m * 100:.1f} cm) not seen in {frames} camera frames: "
                              "lay it flat on the table in the camera's view, or give --target X Y")
    return np.mean(np.asarray(seen), axis=0)


def sim_object_tags(tagged) -> list[ObjectTag]:
    """``ObjectTag`` list for a ``pushjax.real.sim_scene.TaggedScene`` (tag mount and heights
    as one would measure them on the real object; not the camera, which stays unknown)."""
    from pushjax.scene import object_rest_height
    m, ids = tagged.scene.model, tagged.scene.ids
    com_z = object_rest_height(m, ids) + float(m.body_ipos[ids.object_body][2])
    out = []
    for tid, spec in tagged.object_tags.items():
        out.append(ObjectTag(tid, spec.size_m, invert_T(spec.T_mount_tag), com_z + float(spec.T_mount_tag[2, 3])))
    return out
