"""The object's footprint in the table plane and the shape descriptor a policy may observe
(``TaskConfig.observe_object_shape``; our addition, not in the paper).

**Footprint:** the xy corners of the object's colliding geoms (boxes: their eight corners; meshes: their
vertices), in the object's body frame, about its centre of mass (``body_ipos``), m. Built once
per object from the compiled ``MjModel`` (``footprint_xy``), the same for MJX training, C MuJoCo
evaluation and the real robot (which reads the object's MJCF file).

**Descriptor:** the support function of the footprint about the CoM in K fixed base-frame
directions, ``h_k = max_v (R(psi) v) . u_k`` with ``u_k = (cos 2 pi k / K, sin 2 pi k / K)``
and the object's yaw ``psi``: how far the object reaches from its CoM toward each direction, m.
A pusher that must push the CoM along ``u`` finds the face to push at about ``h(-u)`` behind
it. It describes the convex hull (an L's notch is not seen) and an offset CoM (``h_k`` and
``h_{k + K/2}`` differ). Rotating with the object, it also carries its yaw.
"""
from __future__ import annotations

import mujoco
import numpy as np

from pushjax.geometry import quat_to_mat


def geom_points(model: mujoco.MjModel, g: int) -> np.ndarray:
    """Points (n, 3) spanning geom ``g`` in its own frame."""
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        m = model.geom_dataid[g]
        adr, num = model.mesh_vertadr[m], model.mesh_vertnum[m]
        return np.array(model.mesh_vert[adr:adr + num], float)
    if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:  # object files hold boxes and meshes only
        raise ValueError(f"geom {g}: the footprint takes box and mesh geoms, not type {int(model.geom_type[g])}")
    half = np.array(model.geom_size[g], float)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return signs * half


def colliding_geoms(model: mujoco.MjModel, body: int) -> list[int]:
    """Ids of ``body``'s geoms that collide with something (what the pusher can touch)."""
    return [int(g) for g in np.nonzero(model.geom_bodyid == body)[0]
            if model.geom_contype[g] != 0 or model.geom_conaffinity[g] != 0]


def footprint_xy(model: mujoco.MjModel, body: int) -> np.ndarray:
    """(V, 2) xy of the corners of every colliding geom of ``body``, in the body frame about its
    CoM, m (geoms that collide with nothing, e.g. the AprilTags of the deploy scene, are not part
    of what the pusher touches)."""
    pts = []
    for g in colliding_geoms(model, body):
        p = geom_points(model, g) @ quat_to_mat(model.geom_quat[g]).T + model.geom_pos[g]
        pts.append(p[:, :2])
    if not pts:
        raise ValueError(f"body {body} has no colliding geoms")
    return np.concatenate(pts) - np.asarray(model.body_ipos[body, :2], float)


def stack_footprints(footprints: list[np.ndarray]) -> np.ndarray:
    """(slots, Vmax, 2): footprints of different vertex counts padded with their first vertex
    (a repeated vertex leaves the support function unchanged)."""
    vmax = max(len(f) for f in footprints)
    return np.stack([np.concatenate([f, np.repeat(f[:1], vmax - len(f), axis=0)]) for f in footprints])


def directions(k: int, xp):
    """(K, 2) unit vectors at angles 2 pi k / K in the base frame."""
    a = xp.arange(k) * (2.0 * np.pi / k)
    return xp.stack([xp.cos(a), xp.sin(a)], axis=1)


def support(footprint, yaw, k: int, xp):
    """(K,) support distances, m, of ``footprint`` (V, 2; body frame about the CoM) rotated by
    ``yaw`` (rad), in the K base-frame ``directions``."""
    c, s = xp.cos(yaw), xp.sin(yaw)
    # (R v) . u = v . (R^T u): rotate the directions into the body frame instead of every vertex.
    u = directions(k, xp)
    u_body = xp.stack([c * u[:, 0] + s * u[:, 1], -s * u[:, 0] + c * u[:, 1]], axis=1)
    return xp.max(u_body @ xp.asarray(footprint).T, axis=1)
