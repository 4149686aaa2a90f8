"""A simulated stand-in for the real setup: the pushjax scene plus AprilTags and a camera.

Built programmatically on top of ``pushjax.scene.build_spec`` (the object files in
``mjcf/objects/`` are not touched):

* the object carries an AprilTag 36h11 texture (with a white quiet zone) on a thin,
  visual-only, massless box on its top face, centred over its centre of mass;
* the hand carries a second tag (visual only) on its +x face, used for hand-eye
  calibration, as one would tape a tag on the real hand;
* optionally a third tag lies flat on the table and marks the target (a mocap body, moved with
  ``place_target_tag``), as one would lay a printed tag where the object should go;
* a fixed camera ``table_cam`` looks at the table. Its pose is stored in the model (the
  simulator needs it to render), but the deployment loop never reads it: it uses the
  pose recovered by hand-eye calibration. Only tests and the benchmark read
  ``true_T_base_cam`` to score the calibration.

Tag frames follow ``pushjax.real.perception`` (x right, y up on the printed tag, z out of
the face). Base frame = MuJoCo world. Units: metres, radians.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import tempfile
from dataclasses import dataclass, field

import mujoco
import numpy as np

from pushjax.real.perception import CameraIntrinsics, write_tag_texture_png
from pushjax.real.tags import (HAND_TAG_ID, OBJECT_TAG_ID, SIDE_TAG_IDS, TAG_CELLS, TAG_MARGIN_CELLS,
                               TAG_THICKNESS_M, TARGET_TAG_SIZE_M)
from pushjax.real.transforms import invert_T, make_T
from pushjax.scene import BUILTIN_OBJECTS, Scene, _compile, build_scene, build_spec, object_rest_height, resolve_ids

CAMERA_NAME = "table_cam"
OBJECT_TAG_GEOM = "object_tag"
HAND_TAG_GEOM = "hand_tag"
TARGET_TAG_BODY = "target_tag"
TARGET_TAG_LIFT_M = 0.0005   # the tag lies on the arena's target marker (a 0.5 mm disc): not hidden by it
IMAGE_H, IMAGE_W = 480, 640
# OpenCV optical frame (x right, y down, z forward) in the MuJoCo camera frame
# (x right, y up, looking along -z).
R_MJCAM_CV = np.diag([1.0, -1.0, -1.0])
# The tag frame is the textured box's +z face frame (found once by rendering: MuJoCo maps a
# 2-D texture on a box face with the image's rows along the face's -y axis).


@dataclass(frozen=True)
class CameraSpec:
    """Where the simulated camera is (base frame) and its vertical field of view."""

    # In front of the table and to the target's side, 25 deg above the table: it sees the
    # object's +x and -y faces, which the hand (above the object, behind it while pushing
    # toward -y) does not cover.
    pos: tuple[float, float, float] = (0.944, -0.394, 0.30)
    look_at: tuple[float, float, float] = (0.52, 0.03, 0.02)
    fovy_deg: float = 28.0


@dataclass(frozen=True)
class TagSpec:
    tag_id: int
    size_m: float               # edge of the black square, m
    T_mount_tag: np.ndarray     # tag pose in the body it is mounted on (object: its CoM frame)


@dataclass(frozen=True)
class TaggedScene:
    scene: Scene
    camera: str
    intrinsics: CameraIntrinsics
    object_tags: dict            # tag id -> TagSpec, T_mount_tag = T_com_tag (object CoM frame -> tag)
    hand_tag: TagSpec            # T_mount_tag = T_pusher_tag (unknown to calibration)
    texture_dir: str = field(default="")
    target_tag: TagSpec | None = None   # T_mount_tag = the tag on the table-top frame of its mocap body


def place_target_tag(model: mujoco.MjModel, data: mujoco.MjData, target_xy) -> None:
    """Lay the target tag of a ``build_tagged_scene(..., target_tag_id=...)`` scene with its
    centre at ``target_xy`` (m, base frame) on the table, then update the kinematics."""
    body = model.body(TARGET_TAG_BODY)
    data.mocap_pos[int(model.body_mocapid[body.id])] = [float(target_xy[0]), float(target_xy[1]), 0.0]
    mujoco.mj_kinematics(model, data)


def _quat(R) -> list:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, float).reshape(-1))
    return list(q)


def look_at_quat(pos, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """MuJoCo camera quaternion (w, x, y, z) looking from ``pos`` at ``target``."""
    pos, target, up = (np.asarray(v, float) for v in (pos, target, up))
    z = pos - target
    z /= np.linalg.norm(z)                 # camera looks along -z
    x = np.cross(up, z)
    if np.linalg.norm(x) < 1e-9:
        x = np.array([0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.column_stack([x, y, z]).reshape(-1))
    return q


def _geom_xy_vertices(model: mujoco.MjModel, g: int) -> tuple[np.ndarray, float]:
    """xy of a geom's vertices in the body frame, and its top z."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[g])
    R = R.reshape(3, 3)
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        mid = model.geom_dataid[g]
        a, n = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        v = model.mesh_vert[a:a + n]
    else:
        h = model.geom_size[g]
        v = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    w = v @ R.T + model.geom_pos[g]
    return w[:, :2], float(w[:, 2].max())


def _inscribed_square_half(points_xy: np.ndarray, center_xy: np.ndarray) -> float:
    """Half side of the largest axis-aligned square centred at ``center_xy`` inside the
    convex hull of ``points_xy``."""
    import cv2
    hull = cv2.convexHull(points_xy.astype(np.float32)).reshape(-1, 2).astype(np.float64)
    lo, hi = 0.0, 1.0
    for _ in range(40):
        a = 0.5 * (lo + hi)
        corners = center_xy + a * np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]])
        inside = all(cv2.pointPolygonTest(hull.astype(np.float32), tuple(map(float, c)), False) >= 0 for c in corners)
        lo, hi = (a, hi) if inside else (lo, a)
    return lo


def true_T_base_cam(model: mujoco.MjModel, data: mujoco.MjData, camera: str = CAMERA_NAME) -> np.ndarray:
    """Ground-truth OpenCV camera pose in the base frame (for scoring calibration only)."""
    c = model.camera(camera).id
    R = data.cam_xmat[c].reshape(3, 3) @ R_MJCAM_CV
    return make_T(R, data.cam_xpos[c])


def build_tagged_scene(object_name: str = "block", camera: CameraSpec = CameraSpec(),
                       object_tag_id: int = OBJECT_TAG_ID, hand_tag_id: int = HAND_TAG_ID, hand_tag_size_m: float = 0.036,
                       side_tags: bool = True, side_tag_ids: tuple[int, ...] = SIDE_TAG_IDS,
                       texture_px: int = 1024, texture_dir: str | None = None,
                       target_tag_id: int | None = None, target_tag_size_m: float = TARGET_TAG_SIZE_M) -> TaggedScene:
    """The pushjax scene for ``object_name`` with tags on the object and hand and a camera;
    with ``target_tag_id``, also a tag flat on the table marking the target (``place_target_tag``)."""
    base = build_scene(object_name)        # to measure the object's top face
    m0, ids0 = base.model, base.ids
    com = np.array(m0.body_ipos[ids0.object_body])
    pts, top = [], -np.inf
    for g in ids0.object_geoms:
        xy, zt = _geom_xy_vertices(m0, int(g))
        pts.append(xy)
        top = max(top, zt)
    half = _inscribed_square_half(np.concatenate(pts), com[:2])
    total = min(2 * half * 0.95, 0.05)   # textured square (black square + quiet zone)
    frac = TAG_CELLS / (TAG_CELLS + 2 * TAG_MARGIN_CELLS)
    obj_tag_size = total * frac

    tdir = pathlib.Path(texture_dir or tempfile.mkdtemp(prefix="pushjax_tags_"))
    margin_px = int(round(texture_px * TAG_MARGIN_CELLS / TAG_CELLS))

    spec, path = build_spec(object_name)
    all_ids = [object_tag_id, hand_tag_id] + (list(side_tag_ids) if side_tags else []) + \
        ([] if target_tag_id is None else [target_tag_id])
    if len(set(all_ids)) != len(all_ids):
        raise ValueError(f"tag ids must be distinct, got {all_ids}")
    for tid in all_ids:
        png = write_tag_texture_png(tdir / f"tag36h11_{tid}.png", tid, texture_px, margin_px=margin_px)
        spec.add_texture(name=f"tag{tid}_tex", type=mujoco.mjtTexture.mjTEXTURE_2D, file=str(png))
        mat = spec.add_material(name=f"tag{tid}_mat", rgba=[1, 1, 1, 1], specular=0.0, shininess=0.0,
                                reflectance=0.0, emission=0.35)
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"tag{tid}_tex"

    def tag_geom(body, name, size_total, pos, quat, tex=None):
        return body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX,
                             size=[size_total / 2, size_total / 2, TAG_THICKNESS_M / 2],
                             pos=list(pos), quat=list(quat), material=f"{tex}_mat", contype=0, conaffinity=0,
                             group=1, mass=0.0, density=0.0)

    # Object tags: one on the top face (id object_tag_id), centred over the CoM, and one on
    # each side (+x, +y, -x, -y: ids side_tag_ids), centred at the CoM's height, so that a
    # tag stays visible while the hand covers the top face during a push.
    obj = spec.body("object")
    allpts = np.concatenate(pts)
    tags = {}
    R_top = np.eye(3)
    tag_geom(obj, OBJECT_TAG_GEOM, total, [com[0], com[1], top + TAG_THICKNESS_M / 2], _quat(R_top),
             tex=f"tag{object_tag_id}")
    tags[object_tag_id] = make_T(R_top, [0.0, 0.0, top + TAG_THICKNESS_M - com[2]])
    if side_tags:
        bottom = -object_rest_height(m0, ids0)
        mid = 0.5 * (top + bottom)
        side_total = min(0.9 * (top - bottom), 0.05)
        ez = np.array([0.0, 0.0, 1.0])
        for k, tid in enumerate(side_tag_ids):
            ang = k * math.pi / 2
            n = np.array([math.cos(ang), math.sin(ang), 0.0])
            reach = float(np.max((allpts - com[:2]) @ n[:2]))
            R_t = np.column_stack([np.cross(ez, n), ez, n])
            p = com + n * (reach + TAG_THICKNESS_M / 2)
            p[2] = mid
            tag_geom(obj, f"{OBJECT_TAG_GEOM}_{tid}", side_total, p, _quat(R_t), tex=f"tag{tid}")
            tags[tid] = make_T(R_t, p + n * TAG_THICKNESS_M / 2 - com)
        side_size = side_total * frac
    else:
        side_size = 0.0

    # Hand tag on the +x face of the hand's box geom (its size and position read from the model).
    hand = spec.body("hand")
    hand_box = max((g for g in hand.geoms if g.type == mujoco.mjtGeom.mjGEOM_BOX), key=lambda g: float(np.prod(g.size)))
    hand_total = hand_tag_size_m / frac
    # tag z (out of the face) = hand +x, tag y (up on the print) = hand -z (away from the fingers), x = hand -y
    R_face_np = np.column_stack([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    face_pos = np.array([hand_box.pos[0] + hand_box.size[0] + TAG_THICKNESS_M / 2, hand_box.pos[1], hand_box.pos[2]])
    tag_geom(hand, HAND_TAG_GEOM, hand_total, face_pos, _quat(R_face_np), tex=f"tag{hand_tag_id}")

    # Target tag: flat on the table (tag +z up, +x along the base x axis), on a mocap body whose
    # frame is the table top under the tag's centre; visual only, like the others.
    target_spec = None
    if target_tag_id is not None:
        tbody = spec.worldbody.add_body(name=TARGET_TAG_BODY, mocap=True, pos=[0.5, -0.1, 0.0])
        tag_geom(tbody, f"{TARGET_TAG_BODY}_geom", target_tag_size_m / frac,
                 [0.0, 0.0, TARGET_TAG_LIFT_M + TAG_THICKNESS_M / 2], [1.0, 0.0, 0.0, 0.0], tex=f"tag{target_tag_id}")
        target_spec = TagSpec(target_tag_id, target_tag_size_m,
                              make_T(np.eye(3), [0.0, 0.0, TARGET_TAG_LIFT_M + TAG_THICKNESS_M]))

    cam_q = look_at_quat(camera.pos, camera.look_at)
    spec.worldbody.add_camera(name=CAMERA_NAME, pos=list(camera.pos), quat=list(cam_q), fovy=camera.fovy_deg)

    model = _compile(spec, path)
    ids = resolve_ids(model)
    # resolve_ids lists every geom of the object body; keep only the physical ones.
    tag_gids = {g for g in ids.object_geoms if model.geom(int(g)).name.startswith(OBJECT_TAG_GEOM)}
    ids = dataclasses.replace(ids, object_geoms=np.array([g for g in ids.object_geoms if g not in tag_gids]))
    name = object_name if object_name in BUILTIN_OBJECTS else path.stem
    scene = Scene(model=model, ids=ids, object_name=name, object_path=str(path))
    # Hand tag in the pusher-site frame (ground truth; calibration estimates it itself).
    site = model.site("pusher")
    T_hand_site = make_T(np.eye(3), model.site_pos[site.id])
    T_hand_tag = make_T(R_face_np, face_pos + [TAG_THICKNESS_M / 2, 0, 0])
    intr = CameraIntrinsics.from_fovy(camera.fovy_deg, IMAGE_W, IMAGE_H)
    return TaggedScene(scene=scene, camera=CAMERA_NAME, intrinsics=intr,
                       object_tags={tid: TagSpec(tid, obj_tag_size if tid == object_tag_id else side_size, T)
                                    for tid, T in tags.items()},
                       hand_tag=TagSpec(hand_tag_id, hand_tag_size_m, invert_T(T_hand_site) @ T_hand_tag),
                       texture_dir=str(tdir), target_tag=target_spec)
