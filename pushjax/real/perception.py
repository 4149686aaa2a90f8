"""AprilTag perception for a fixed external camera (pure OpenCV, CPU).

Frames
------
* ``cam``: OpenCV camera frame -- origin at the optical centre, x right,
  y down, z forward along the optical axis (metres).
* ``tag``: origin at the centre of the tag's black square, x to the right
  and y up on the printed tag (as you read it), z out of the tag face toward
  the viewer (OpenCV ArUco convention). A tag seen upright and head-on
  therefore has ``T_cam_tag[:3, :3] == diag(1, -1, -1)``.
* ``base``: robot base frame; ``object``: the pushed object's frame.

``tag_size_m`` is always the edge length of the tag's outer *black* square
(the white quiet zone around it is excluded), in metres.

Pixel coordinates follow OpenCV: the centre of pixel (col u, row v) is at
(u, v); the image spans [-0.5, W-0.5] x [-0.5, H-0.5].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from pushjax.errors import PushjaxError
from pushjax.real.transforms import T_from_rvec_tvec, yaw_from_T

__all__ = [
    "PerceptionError",
    "CameraIntrinsics",
    "TagDetection",
    "AprilTagDetector",
    "tag_object_points",
    "draw_tag_texture",
    "write_tag_texture_png",
    "object_pose_in_base",
    "planar_pose",
]

_FAMILIES = {
    "36h11": cv2.aruco.DICT_APRILTAG_36h11,
    "36h10": cv2.aruco.DICT_APRILTAG_36h10,
    "25h9": cv2.aruco.DICT_APRILTAG_25h9,
    "16h5": cv2.aruco.DICT_APRILTAG_16h5,
}


class PerceptionError(PushjaxError, RuntimeError):
    """Invalid perception input or configuration (bad image, bad intrinsics, ...)."""


def _dictionary(family: str):
    try:
        return cv2.aruco.getPredefinedDictionary(_FAMILIES[family])
    except KeyError:
        raise PerceptionError(
            f"unknown AprilTag family {family!r}; supported: {sorted(_FAMILIES)}"
        ) from None


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole camera intrinsics in pixels, OpenCV pixel convention.

    ``dist`` holds OpenCV distortion coefficients (k1, k2, p1, p2[, k3, ...]);
    the default is a distortion-free camera (e.g. a MuJoCo render).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    dist: tuple[float, ...] = field(default=(0.0, 0.0, 0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        object.__setattr__(self, "dist", tuple(float(d) for d in self.dist))
        if not (self.fx > 0 and self.fy > 0):
            raise PerceptionError(f"focal lengths must be > 0, got fx={self.fx}, fy={self.fy}")
        if not (int(self.width) > 0 and int(self.height) > 0):
            raise PerceptionError(f"image size must be > 0, got {self.width}x{self.height}")
        if len(self.dist) not in (4, 5, 8, 12, 14):
            raise PerceptionError(
                f"dist must have 4, 5, 8, 12 or 14 coefficients, got {len(self.dist)}"
            )

    @property
    def K(self) -> np.ndarray:
        """3x3 camera matrix (float64)."""
        return np.array(
            [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]],
            dtype=np.float64,
        )

    @property
    def dist_coeffs(self) -> np.ndarray:
        """Distortion coefficients as an (N,) float64 array for OpenCV."""
        return np.asarray(self.dist, dtype=np.float64)

    @classmethod
    def from_fovy(cls, fovy_deg: float, width: int, height: int) -> "CameraIntrinsics":
        """Ideal pinhole camera from a vertical field of view (MuJoCo ``fovy``).

        ``fy = (height / 2) / tan(fovy / 2)``, ``fx = fy`` (square pixels), and
        the principal point at the image centre, ``((width-1)/2, (height-1)/2)``
        in OpenCV's pixel-centre convention.
        """
        if not 0.0 < fovy_deg < 180.0:
            raise PerceptionError(f"fovy_deg must be in (0, 180), got {fovy_deg}")
        fy = (height / 2.0) / math.tan(math.radians(fovy_deg) / 2.0)
        return cls(
            fx=fy, fy=fy, cx=(width - 1) / 2.0, cy=(height - 1) / 2.0,
            width=int(width), height=int(height),
        )


@dataclass(frozen=True, eq=False)
class TagDetection:
    """One detected tag.

    tag_id: tag id within the family.
    T_cam_tag: (4,4) pose of the tag frame in the camera frame (metres).
    corners_px: (4,2) corner pixels, order top-left, top-right, bottom-right,
        bottom-left of the printed tag (i.e. tag-frame (-s,+s), (+s,+s),
        (+s,-s), (-s,-s) with s = tag_size/2).
    reprojection_error_px: RMS corner reprojection error of the pose (pixels).
    """

    tag_id: int
    T_cam_tag: np.ndarray
    corners_px: np.ndarray
    reprojection_error_px: float


def tag_object_points(tag_size_m: float) -> np.ndarray:
    """(4,3) tag corners in the tag frame, in ArUco corner order (metres)."""
    s = tag_size_m / 2.0
    return np.array(
        [[-s, s, 0.0], [s, s, 0.0], [s, -s, 0.0], [-s, -s, 0.0]], dtype=np.float64
    )


def _to_gray(image) -> np.ndarray:
    if image is None:
        raise PerceptionError("image is None (camera returned no frame?)")
    if not isinstance(image, np.ndarray):
        raise PerceptionError(f"image must be a numpy array, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise PerceptionError(f"image must be uint8, got dtype {image.dtype}")
    if image.ndim == 2:
        gray = image
    elif image.ndim == 3 and image.shape[2] == 1:
        gray = image[:, :, 0]
    elif image.ndim == 3 and image.shape[2] == 3:
        # RGB vs BGR only changes the luminance weights; detection is unaffected.
        gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    else:
        raise PerceptionError(
            f"image must have shape (H,W), (H,W,1) or (H,W,3), got {image.shape}"
        )
    if gray.shape[0] < 8 or gray.shape[1] < 8:
        raise PerceptionError(f"image too small: {image.shape}")
    return np.ascontiguousarray(gray)


def _refine_corners_by_edges(
    gray: np.ndarray, corners: np.ndarray, cells: int, max_shift_px: float = 2.0
) -> np.ndarray:
    """Refine the 4 tag corners by fitting straight lines to the tag's outer edges.

    For points along each side, the dark->bright intensity profile along the
    outward normal is sampled (bilinear) and the edge located at its
    gradient-weighted centroid; a total-least-squares line is fitted per side
    and adjacent lines are intersected. ``cv2.cornerSubPix`` alone is biased
    ~0.2 px toward the inside of a convex (L-shaped) corner, which at 0.5 m
    is a ~2 mm depth error for an 8 cm tag; this removes that bias. Falls
    back to the input corners if anything looks wrong.
    """
    c = np.asarray(corners, dtype=np.float64).reshape(4, 2)
    centre = c.mean(axis=0)
    img = gray.astype(np.float32)
    lines = []
    for k in range(4):
        a, b = c[k], c[(k + 1) % 4]
        length = float(np.linalg.norm(b - a))
        if length < 4 * cells:  # too small to sample inside the border cell
            return c
        d = (b - a) / length
        n = np.array([-d[1], d[0]])
        if np.dot(n, (a + b) / 2 - centre) < 0:
            n = -n  # point outward (black border -> white quiet zone)
        r = min(3.0, 0.45 * length / cells)  # stay inside the black border cell
        s = np.arange(-r, r + 1e-9, 0.25)
        t = np.linspace(0.1, 0.9, max(8, int(length / 2)))
        P = a + t[:, None] * length * d
        Q = (P[:, None, :] + s[None, :, None] * n).astype(np.float32)
        prof = cv2.remap(img, Q[..., 0], Q[..., 1], cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)
        g = np.clip(np.diff(prof, axis=1), 0.0, None)
        s_mid = 0.5 * (s[1:] + s[:-1])
        w = g.sum(axis=1)
        ok = w > 0.25 * np.median(w) + 1e-6
        if ok.sum() < 4:
            return c
        E = P[ok] + ((g[ok] * s_mid).sum(axis=1) / w[ok])[:, None] * n
        m = E.mean(axis=0)
        _, _, vt = np.linalg.svd(E - m)
        normal = np.array([-vt[0][1], vt[0][0]])
        lines.append((normal, float(normal @ m)))
    out = np.empty_like(c)
    for k in range(4):
        (n1, d1), (n2, d2) = lines[(k - 1) % 4], lines[k]
        A = np.array([n1, n2])
        if abs(np.linalg.det(A)) < 1e-3:
            return c
        out[k] = np.linalg.solve(A, [d1, d2])
    if not np.all(np.isfinite(out)) or np.max(np.linalg.norm(out - c, axis=1)) > max_shift_px:
        return c
    return out


class AprilTagDetector:
    """Detect an AprilTag and estimate its 6-DoF pose in the camera frame.

    Args:
        tag_size_m: edge length of the tag's black square, metres.
        family: AprilTag family ("36h11", "36h10", "25h9", "16h5").
        tag_id: if given, only this id is reported; otherwise the largest
            (usually closest) visible tag is reported by :meth:`detect`.
        refine_edges: after OpenCV's sub-pixel corner refinement, refit the
            corners from the tag's four straight outer edges (removes a
            ~0.2 px inward corner bias; needs a light quiet zone around the
            tag). Pixels are used as-is, so with strong lens distortion
            prefer undistorted images.
    """

    def __init__(
        self,
        tag_size_m: float,
        family: str = "36h11",
        tag_id: int | None = None,
        refine_edges: bool = True,
    ):
        if not tag_size_m > 0:
            raise PerceptionError(f"tag_size_m must be > 0, got {tag_size_m}")
        self.tag_size_m = float(tag_size_m)
        self.family = family
        self.tag_id = tag_id
        self.refine_edges = bool(refine_edges)
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.cornerRefinementWinSize = 5
        params.cornerRefinementMaxIterations = 50
        params.cornerRefinementMinAccuracy = 0.01
        dictionary = _dictionary(family)
        self._cells = dictionary.markerSize + 2 * params.markerBorderBits
        self._detector = cv2.aruco.ArucoDetector(dictionary, params)
        self._obj_pts = tag_object_points(self.tag_size_m)

    def detect_all(self, image: np.ndarray, intrinsics: CameraIntrinsics) -> list[TagDetection]:
        """All visible tags (filtered to ``tag_id`` if set), largest first."""
        gray = _to_gray(image)
        if gray.shape != (intrinsics.height, intrinsics.width):
            raise PerceptionError(
                f"image is {gray.shape[1]}x{gray.shape[0]} but intrinsics are for "
                f"{intrinsics.width}x{intrinsics.height}"
            )
        corners, ids, _ = self._detector.detectMarkers(gray)
        if ids is None or len(ids) == 0:
            return []
        K, dist = intrinsics.K, intrinsics.dist_coeffs
        out = []
        for c, i in zip(corners, ids.reshape(-1)):
            if self.tag_id is not None and int(i) != self.tag_id:
                continue
            img_pts = np.asarray(c, dtype=np.float64).reshape(4, 2)
            if self.refine_edges:
                img_pts = _refine_corners_by_edges(gray, img_pts, self._cells)
            ok, rvec, tvec = cv2.solvePnP(
                self._obj_pts, img_pts, K, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE
            )
            if not ok:
                continue
            proj, _ = cv2.projectPoints(self._obj_pts, rvec, tvec, K, dist)
            err = float(np.sqrt(np.mean(np.sum((proj.reshape(4, 2) - img_pts) ** 2, axis=1))))
            out.append(
                TagDetection(
                    tag_id=int(i),
                    T_cam_tag=T_from_rvec_tvec(rvec, tvec),
                    corners_px=img_pts,
                    reprojection_error_px=err,
                )
            )
        out.sort(key=lambda d: -abs(cv2.contourArea(d.corners_px.astype(np.float32))))
        return out

    def detect(self, image: np.ndarray, intrinsics: CameraIntrinsics) -> TagDetection | None:
        """The requested (or largest) tag, or ``None`` if none is seen.

        Raises PerceptionError for a None / non-uint8 / wrongly-shaped image or
        an image whose size does not match ``intrinsics``.
        """
        dets = self.detect_all(image, intrinsics)
        return dets[0] if dets else None


def draw_tag_texture(
    tag_id: int,
    px: int,
    border_bits: int = 1,
    margin_px: int = 0,
    family: str = "36h11",
) -> np.ndarray:
    """Tag image as uint8 grayscale (0 black, 255 white).

    The black square (whose physical edge is ``tag_size_m``) spans ``px``
    pixels; a white quiet zone of ``margin_px`` pixels is added on every
    side, so the result is ``(px + 2*margin_px)`` square. For a texture of
    physical edge L, the black square is ``L * px / (px + 2*margin_px)``.
    Row 0 is the top of the printed tag (tag +y).
    """
    d = _dictionary(family)
    n_ids = d.bytesList.shape[0]
    if not 0 <= tag_id < n_ids:
        raise PerceptionError(f"tag_id must be in [0, {n_ids}) for family {family}, got {tag_id}")
    cells = d.markerSize + 2 * border_bits
    if px < cells:
        raise PerceptionError(f"px must be >= {cells} for family {family}, got {px}")
    if margin_px < 0:
        raise PerceptionError(f"margin_px must be >= 0, got {margin_px}")
    img = cv2.aruco.generateImageMarker(d, int(tag_id), int(px), borderBits=int(border_bits))
    if margin_px:
        img = cv2.copyMakeBorder(
            img, margin_px, margin_px, margin_px, margin_px, cv2.BORDER_CONSTANT, value=255
        )
    return img


def write_tag_texture_png(path: str | Path, tag_id: int, px: int = 512, **kwargs) -> Path:
    """Write :func:`draw_tag_texture` output as a PNG (e.g. a MuJoCo texture
    file); extra keyword args go to :func:`draw_tag_texture`. Returns the path."""
    path = Path(path)
    img = draw_tag_texture(tag_id, px, **kwargs)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), img):
        raise PerceptionError(f"failed to write tag texture to {path}")
    return path


def object_pose_in_base(
    T_base_cam: np.ndarray, T_cam_tag: np.ndarray, T_tag_object: np.ndarray
) -> np.ndarray:
    """``T_base_object = T_base_cam @ T_cam_tag @ T_tag_object``.

    T_base_cam: camera pose in the robot base (from hand-eye calibration).
    T_cam_tag: tag pose in the camera (from :class:`AprilTagDetector`).
    T_tag_object: fixed object pose in the tag frame (how the tag is mounted).
    """
    mats = [np.asarray(m, dtype=np.float64) for m in (T_base_cam, T_cam_tag, T_tag_object)]
    for name, m in zip(("T_base_cam", "T_cam_tag", "T_tag_object"), mats):
        if m.shape != (4, 4):
            raise PerceptionError(f"{name} must be 4x4, got shape {m.shape}")
    return mats[0] @ mats[1] @ mats[2]


def planar_pose(T_base_object: np.ndarray) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of the object in the base frame: metres, metres, radians
    (yaw about base z of the object's x axis, in (-pi, pi])."""
    T = np.asarray(T_base_object, dtype=np.float64)
    return float(T[0, 3]), float(T[1, 3]), yaw_from_T(T)

