"""Compose the pushing scene: the arena (table, Panda pusher, target) plus one object file.

An object file is a small MJCF whose worldbody holds one body named ``object`` with box or
convex-mesh geoms (see ``mjcf/objects/generate.py``). The loader

* checks the file (readable, parses, has a body ``object``, only geoms MJX can collide),
* attaches the body to the arena, adding a free joint if the file has none,
* sets the object's contact bits (contype=0, conaffinity=3: it touches table and pusher),
* adds one MJCF contact sensor per pusher/object geom pair. Contact sensors read the same
  numbers on MJX's JAX and Warp backends and in C MuJoCo, so the contact reward is computed
  from them everywhere (raw contact arrays differ between backends),
* resolves every id the task needs once, into a frozen ``SceneIds``.
"""
from __future__ import annotations

import dataclasses

import os
import pathlib
from dataclasses import dataclass

import mujoco
import numpy as np

from pushjax import footprint
from pushjax.config import BUILTIN_OBJECTS, MJCF_DIR, OBJECTS_DIR
from pushjax.errors import PushjaxError, first_line

ARENA_XML = MJCF_DIR / "arena.xml"
PUSHER_GEOMS = ("pusher_fingers",)
PUSHER_SITE = "pusher"
ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
OBJECT_BODY = "object"
# Values per contact-sensor slot: found, force (3, contact frame), pos (3), normal (3), tangent (3).
SENSOR_SLOT_SIZE = 13
SENSOR_SLOTS = 4
# Contact-sensor data spec: found | force | pos | normal | tangent; reduce = maxforce.
_SENSOR_INTPRM = (115, 2, SENSOR_SLOTS)
_SUPPORTED_GEOMS = {mujoco.mjtGeom.mjGEOM_BOX: "box", mujoco.mjtGeom.mjGEOM_MESH: "mesh"}


class ObjectFileError(PushjaxError, ValueError):
    """An object file cannot be used; the message says what is wrong and what to do."""


@dataclass(frozen=True)
class SceneIds:
    """Indices into MjModel/MjData arrays for the quantities the task reads."""

    arm_qpos_adr: np.ndarray      # (7,) qpos addresses of joint1..joint7
    arm_dof_adr: np.ndarray       # (7,) dof addresses of joint1..joint7
    arm_ctrl: np.ndarray          # (7,) actuator ids driving joint1..joint7
    object_body: int
    object_qpos_adr: int          # start of the object's free joint (pos 3, quat 4)
    object_dof_adr: int
    object_geoms: np.ndarray      # geom ids of the object
    pusher_site: int
    target_mocap: int
    contact_sensor_adr: np.ndarray  # (n_pairs,) sensordata address of each contact sensor
    nominal_mass: float           # kg, object mass in the file
    nominal_inertia: np.ndarray   # (3,) object body inertia in the file
    footprint_xy: np.ndarray      # (V, 2) m, geom corners in the object frame about the CoM (pushjax.footprint)
    # A family scene (``build_family_scene``) holds several objects, one active per episode
    # (slot 0 = the fields above); None for a one-object scene. object_geoms then lists every
    # object's geoms (friction is set on all: parked objects touch nothing but the table).
    slot_bodies: np.ndarray | None = None      # (K,) body ids
    slot_qpos_adr: np.ndarray | None = None    # (K,) free-joint qpos addresses
    slot_dof_adr: np.ndarray | None = None     # (K,) free-joint dof addresses
    slot_nominal_mass: np.ndarray | None = None  # (K,) kg
    slot_footprint_xy: np.ndarray | None = None  # (K, Vmax, 2) m, padded (footprint.stack_footprints)

    @property
    def slots(self) -> int:
        return 1 if self.slot_bodies is None else len(self.slot_bodies)


@dataclass(frozen=True)
class Scene:
    model: mujoco.MjModel
    ids: SceneIds
    object_name: str
    object_path: str


def resolve_object_path(name_or_path: str) -> pathlib.Path:
    """A built-in object name (``block``, ``triangle`` ...) or a path to an object file."""
    if name_or_path in BUILTIN_OBJECTS:
        return OBJECTS_DIR / f"{name_or_path}.xml"
    path = pathlib.Path(name_or_path)
    if path.suffix != ".xml" and not path.exists():
        raise ObjectFileError(
            f"unknown object {name_or_path!r}: use one of {', '.join(BUILTIN_OBJECTS)} or a path to an MJCF file"
        )
    return path


def _load_object_spec(path: pathlib.Path) -> mujoco.MjSpec:
    if not path.is_file():
        raise ObjectFileError(f"object file {path} does not exist or is not a file")
    if not os.access(path, os.R_OK):
        raise ObjectFileError(f"object file {path} is not readable (check its permissions)")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        text = str(exc).strip()
        if "could not find decoder" in text:  # no .xml suffix: MuJoCo does not know how to read it
            raise ObjectFileError(f"object file {path} is not an .xml file (MJCF); name it NAME.xml") from None
        msg = "; ".join(line.strip().rstrip(":") for line in text.splitlines() if line.strip()) or first_line(exc)
        raise ObjectFileError(f"object file {path} is not valid MJCF: {msg}") from None


def _validate_object(spec: mujoco.MjSpec, path: pathlib.Path) -> mujoco.MjsBody:
    body = spec.body(OBJECT_BODY)
    if body is None:
        raise ObjectFileError(
            f"object file {path} has no body named '{OBJECT_BODY}': put the object's geoms in "
            f"<worldbody><body name=\"{OBJECT_BODY}\">...</body></worldbody>"
        )
    geoms = body.find_all(mujoco.mjtObj.mjOBJ_GEOM)
    if not geoms:
        raise ObjectFileError(f"object file {path}: body '{OBJECT_BODY}' has no geoms")
    for g in geoms:
        if g.type not in _SUPPORTED_GEOMS:
            kind = str(g.type).split("_")[-1].lower()
            hint = ("MJX has no cylinder-box or cylinder-mesh collision: model a round object as a "
                    "many-sided convex mesh prism (see mjcf/objects/circle.xml)") if kind == "cylinder" else \
                "use box or convex mesh geoms"
            raise ObjectFileError(
                f"object file {path}: geom '{g.name or '(unnamed)'}' is a {kind}, which the pusher "
                f"cannot collide with in MJX; {hint}"
            )
    for b in body.find_all(mujoco.mjtObj.mjOBJ_BODY):
        if b.name != OBJECT_BODY:
            raise ObjectFileError(f"object file {path}: body '{OBJECT_BODY}' must have no child bodies (found '{b.name}')")
    return body


def _attach_object(spec: mujoco.MjSpec, path: pathlib.Path, body_name: str, prefix: str) -> None:
    """Validate the object file at ``path`` and attach its object body to ``spec`` as
    ``body_name`` (free joint, collision settings, one contact sensor per pusher geom x object geom)."""
    obj_spec = _load_object_spec(path)
    body = _validate_object(obj_spec, path)
    frame = spec.worldbody.add_frame()
    frame.attach_body(body, prefix, "")  # a prefix keeps the object's names apart
    obj = spec.body(prefix + OBJECT_BODY)
    obj.name = body_name
    joints = obj.find_all(mujoco.mjtObj.mjOBJ_JOINT)
    if not joints:
        obj.add_freejoint(name=f"{body_name}_free")
    elif len(joints) != 1 or joints[0].type != mujoco.mjtJoint.mjJNT_FREE:
        raise ObjectFileError(f"object file {path}: body '{OBJECT_BODY}' may only have one free joint")
    for i, g in enumerate(obj.find_all(mujoco.mjtObj.mjOBJ_GEOM)):
        if not g.name:
            g.name = f"{body_name}_geom{i}"
        g.contype = 0
        g.conaffinity = 3
        g.margin = 0.0
        g.gap = 0.0
        g.condim = 3
    for pusher in PUSHER_GEOMS:
        for g in obj.find_all(mujoco.mjtObj.mjOBJ_GEOM):
            s = spec.add_sensor()
            s.name = f"contact_{pusher}_{g.name}"
            s.type = mujoco.mjtSensor.mjSENS_CONTACT
            s.objtype = mujoco.mjtObj.mjOBJ_GEOM
            s.objname = pusher
            s.reftype = mujoco.mjtObj.mjOBJ_GEOM
            s.refname = g.name
            s.intprm[:3] = _SENSOR_INTPRM


def build_spec(object_name_or_path: str = "block") -> tuple[mujoco.MjSpec, pathlib.Path]:
    path = resolve_object_path(object_name_or_path)
    spec = mujoco.MjSpec.from_file(str(ARENA_XML))
    _attach_object(spec, path, OBJECT_BODY, "object/")
    return spec, path


def _compile(spec: mujoco.MjSpec, path: pathlib.Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except Exception as exc:
        msg = first_line(exc)
        raise ObjectFileError(f"object file {path} does not compile with the arena: {msg}") from None


def resolve_ids(model: mujoco.MjModel) -> SceneIds:
    jids = [model.joint(n).id for n in ARM_JOINTS]
    act_for_joint = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)}
    obj = model.body(OBJECT_BODY)
    obj_jnt = int(model.body_jntadr[obj.id])
    sensors = [i for i in range(model.nsensor) if model.sensor_type[i] == mujoco.mjtSensor.mjSENS_CONTACT]
    geoms = np.nonzero(model.geom_bodyid == obj.id)[0]
    return SceneIds(
        arm_qpos_adr=np.array([model.jnt_qposadr[j] for j in jids]),
        arm_dof_adr=np.array([model.jnt_dofadr[j] for j in jids]),
        arm_ctrl=np.array([act_for_joint[j] for j in jids]),
        object_body=int(obj.id),
        object_qpos_adr=int(model.jnt_qposadr[obj_jnt]),
        object_dof_adr=int(model.jnt_dofadr[obj_jnt]),
        object_geoms=geoms,
        pusher_site=int(model.site(PUSHER_SITE).id),
        target_mocap=int(model.body_mocapid[model.body("target").id]),
        contact_sensor_adr=np.array([model.sensor_adr[i] for i in sensors]),
        nominal_mass=float(model.body_mass[obj.id]),
        nominal_inertia=np.array(model.body_inertia[obj.id]),
        footprint_xy=footprint.footprint_xy(model, obj.id),
    )


def build_scene(object_name_or_path: str = "block") -> Scene:
    """The compiled scene for a built-in object name or an object file path.

    Raises ObjectFileError with a one-line, actionable message for a bad object file.
    """
    spec, path = build_spec(object_name_or_path)
    model = _compile(spec, path)
    name = object_name_or_path if object_name_or_path in BUILTIN_OBJECTS else path.stem
    return Scene(model=model, ids=resolve_ids(model), object_name=name, object_path=str(path))


def family_body_name(k: int) -> str:
    """The body of object slot ``k`` in a family scene (slot 0 is ``object``)."""
    return OBJECT_BODY if k == 0 else f"{OBJECT_BODY}{k}"


def build_family_scene(paths: list, name: str) -> Scene:
    """One scene holding every object file of ``paths`` (a training family): slot k's body is
    ``family_body_name(k)``; the environment keeps one active per episode at the start pose and
    parks the others far from the arm, floating (``pushjax.task_model``)."""
    if not paths:
        raise ObjectFileError(f"object family {name}: no object files")
    spec = mujoco.MjSpec.from_file(str(ARENA_XML))
    for k, path in enumerate(paths):
        _attach_object(spec, resolve_object_path(str(path)), family_body_name(k), f"slot{k}/")
        # Parked objects float (pushjax.task_model.PARK_LIFT_M): gravity compensated, except the
        # episode's active object (PushEnv._model sets its compensation to 0).
        spec.body(family_body_name(k)).gravcomp = 1.0
    model = _compile(spec, pathlib.Path(paths[0]))
    ids = resolve_ids(model)
    bodies = np.array([model.body(family_body_name(k)).id for k in range(len(paths))])
    jnt = model.body_jntadr[bodies]
    ids = dataclasses.replace(
        ids, object_geoms=np.nonzero(np.isin(model.geom_bodyid, bodies))[0], slot_bodies=bodies,
        slot_qpos_adr=np.array(model.jnt_qposadr[jnt]), slot_dof_adr=np.array(model.jnt_dofadr[jnt]),
        slot_nominal_mass=np.array(model.body_mass[bodies]),
        slot_footprint_xy=footprint.stack_footprints([footprint.footprint_xy(model, b) for b in bodies]))
    return Scene(model=model, ids=ids, object_name=name, object_path=str(paths[0]))


def object_rest_height(model: mujoco.MjModel, ids: SceneIds) -> float:
    """Height (m) of the object's body origin when it rests upright on the table (z = 0)."""
    lowest = np.inf
    for g in ids.object_geoms:
        center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half + center
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        z = corners @ rot.reshape(3, 3).T + model.geom_pos[g]
        lowest = min(lowest, float(z[:, 2].min()))
    return -lowest


def object_nominal_friction(model: mujoco.MjModel, ids: SceneIds) -> float:
    return float(model.geom_friction[ids.object_geoms[0], 0])
