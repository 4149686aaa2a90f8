"""Per-episode domain randomization (paper Table 1), shared by every backend.

``draw_episode`` is a pure JAX function of a PRNG key, so the MJX environment (under jit
and vmap) and the C MuJoCo environment (calling it once per episode on the CPU) draw
exactly the same episode for the same key.

``object_physics`` applies a drawn mass and friction to the model's arrays (numpy or
jax.numpy): mass, the inertia tensor (scaled with the mass: same shape, same density
distribution) and the constraint-softness weights MuJoCo derived from the nominal mass at
compile time (``body_invweight0``/``dof_invweight0`` scale with 1/mass, ``dof_M0`` and
``body_subtreemass`` with the mass), exactly as ``mj_setConst`` would recompute them.
Leaving ``dof_M0`` stale makes contacts explode at 5 ms steps (seen: 0.5 kg block shot off
at 400 m/s on first contact). Friction sets the sliding coefficient of the
object's geoms; the table and pusher have 0.5 (the bottom of Table 1's range) and MuJoCo
takes the larger of the two geoms', so the object's value decides.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from pushjax.config import RandomizationConfig, TaskConfig


class EpisodeParams(NamedTuple):
    mass: jax.Array            # () kg
    friction: jax.Array        # () sliding friction coefficient
    object_xy: jax.Array       # (2,) m, base frame
    object_yaw: jax.Array      # () rad
    target_xy: jax.Array       # (2,) m, base frame
    pusher_xy: jax.Array       # (2,) m, base frame: where the pusher starts
    slot: jax.Array = 0        # () int: the active object of a family scene (0 otherwise)


def _uniform(key, lo_hi):
    return jax.random.uniform(key, (), minval=lo_hi[0], maxval=lo_hi[1])


def draw_episode(key: jax.Array, rand: RandomizationConfig, task: TaskConfig,
                 nominal_mass: float, nominal_friction: float) -> EpisodeParams:
    """One episode's randomized parameters (Table 1)."""
    k = jax.random.split(key, 8)
    if rand.randomize_physics:
        mass, friction = _uniform(k[0], rand.mass_range_kg), _uniform(k[1], rand.friction_range)
    else:
        mass, friction = jnp.asarray(nominal_mass, jnp.float32), jnp.asarray(nominal_friction, jnp.float32)
    if rand.randomize_pose:
        obj_xy = jnp.stack([_uniform(k[2], rand.object_x_range_m), _uniform(k[3], rand.object_y_range_m)])
        yaw = _uniform(k[4], rand.object_yaw_range_rad)
    else:
        obj_xy = jnp.array([sum(rand.object_x_range_m) / 2, sum(rand.object_y_range_m) / 2])
        yaw = jnp.zeros(())
    if task.randomize_target:
        target = jnp.stack([_uniform(k[5], task.target_x_range_m), _uniform(k[6], task.target_y_range_m)])
    else:
        target = jnp.asarray(task.target_xy_m, jnp.float32)
    jitter = jax.random.uniform(k[7], (2,), minval=-1.0, maxval=1.0) * task.pusher_start_jitter_m
    pusher = jnp.asarray(task.pusher_start_xy_m, jnp.float32) + jitter
    return EpisodeParams(mass, friction, obj_xy, yaw, target, pusher)


PUSHER_START_TRIES = 16  # candidates of pusher_start's rejection sampling


def pusher_start(key: jax.Array, rand: RandomizationConfig, task: TaskConfig, object_xy, object_radius_m,
                 home_xy) -> jax.Array:
    """Where the pusher starts (2,), m, base frame: ``home_xy`` (the task's start +/- jitter) or,
    with probability ``rand.pusher_start_anywhere_fraction``, a uniform draw over the end-effector
    workspace (``task.ee_x_range_m`` x ``task.ee_y_range_m``) whose distance from ``object_xy``
    (the object's body origin) is at least ``object_radius_m`` (its bounding circle about that
    origin, m; ``TaskModel.start_radius_m``) plus ``rand.pusher_start_clearance_m``, so the
    pusher's centre starts that far outside the circle and never touches the object. Rejection
    sampling over PUSHER_START_TRIES candidates (the first clear one); none clear: ``home_xy``.
    Pure JAX (jit, vmap), the same draw for every backend."""
    k_use, k_x, k_y = jax.random.split(key, 3)
    n = PUSHER_START_TRIES
    xs = jax.random.uniform(k_x, (n,), minval=task.ee_x_range_m[0], maxval=task.ee_x_range_m[1])
    ys = jax.random.uniform(k_y, (n,), minval=task.ee_y_range_m[0], maxval=task.ee_y_range_m[1])
    cand = jnp.stack([xs, ys], axis=1)
    clear = jnp.linalg.norm(cand - object_xy, axis=1) >= object_radius_m + rand.pusher_start_clearance_m
    first = jnp.argmax(clear)
    anywhere = jax.random.uniform(k_use, ()) < rand.pusher_start_anywhere_fraction
    return jnp.where(anywhere & clear[first], cand[first], home_xy)


class ObjectPhysicsFields(NamedTuple):
    body_mass: object
    body_inertia: object
    body_invweight0: object
    dof_invweight0: object
    dof_M0: object
    body_subtreemass: object
    geom_friction: object


def nominal_fields(model) -> ObjectPhysicsFields:
    """The model's arrays that ``object_physics`` rewrites (a MjModel or an mjx.Model)."""
    return ObjectPhysicsFields(model.body_mass, model.body_inertia, model.body_invweight0,
                               model.dof_invweight0, model.dof_M0, model.body_subtreemass,
                               model.geom_friction)


def object_physics(nominal: ObjectPhysicsFields, ids, mass, friction, xp) -> ObjectPhysicsFields:
    """Model arrays with the object's mass (kg) and sliding friction replaced."""
    # Index arrays, not slices: in a family scene the object's body and dofs are traced values.
    b, dofs, geoms = ids.object_body, ids.object_dof_adr + xp.arange(6), ids.object_geoms
    scale = mass / ids.nominal_mass

    def setv(arr, idx, val):
        if xp is jnp:
            return arr.at[idx].set(val)
        out = arr.copy()
        out[idx] = val
        return out

    return ObjectPhysicsFields(
        body_mass=setv(nominal.body_mass, b, mass),
        body_inertia=setv(nominal.body_inertia, b, nominal.body_inertia[b] * scale),
        body_invweight0=setv(nominal.body_invweight0, b, nominal.body_invweight0[b] / scale),
        dof_invweight0=setv(nominal.dof_invweight0, dofs, nominal.dof_invweight0[dofs] / scale),
        dof_M0=setv(nominal.dof_M0, dofs, nominal.dof_M0[dofs] * scale),
        body_subtreemass=setv(setv(nominal.body_subtreemass, b, mass), 0,
                              nominal.body_subtreemass[0] + mass - ids.nominal_mass),
        geom_friction=setv(nominal.geom_friction, (geoms, 0), friction),
    )


def yaw_quat(yaw, xp):
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` rad about world z."""
    z = xp.zeros_like(yaw)
    return xp.stack([xp.cos(yaw / 2), z, z, xp.sin(yaw / 2)])
