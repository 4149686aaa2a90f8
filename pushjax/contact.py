"""Decode MJCF contact-sensor readings into the pusher's total contact force on the object.

Each pusher/object geom pair has one contact sensor (``pushjax.scene``) with 4 slots of 13
values: ``found, f_n, f_t1, f_t2, pos(3), normal(3), tangent(3)``; ``f`` is in the contact
frame, ``pos``/``normal``/``tangent`` in the world frame, and the normal points from the
pusher (geom1) to the object (geom2), so the force the pusher applies to the object is
``f_n * normal + f_t1 * tangent + f_t2 * (normal x tangent)`` (world frame, N).
Empty slots read zero force.

Works with ``numpy`` and ``jax.numpy`` alike (pass the module as ``xp``); under jit the
sensor addresses are static Python ints.
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

from pushjax.scene import SENSOR_SLOT_SIZE, SENSOR_SLOTS


class ContactReading(NamedTuple):
    """The pusher's total contact force on the object.

    force: (3,) world-frame force the pusher applies to the object, N (normal + friction).
    point: (3,) normal-force-weighted contact point, world frame, m (zeros if no contact).
    normal_force: scalar, total normal force, N (>= 0).
    """

    force: object
    point: object
    normal_force: object


def decode(sensordata, sensor_adr: Sequence[int], xp) -> ContactReading:
    """Total pusher-on-object force and its point of application from sensor data."""
    slots = []
    for adr in sensor_adr:
        block = sensordata[int(adr): int(adr) + SENSOR_SLOTS * SENSOR_SLOT_SIZE]
        slots.append(xp.reshape(block, (SENSOR_SLOTS, SENSOR_SLOT_SIZE)))
    s = xp.concatenate(slots, axis=0)
    fn, ft1, ft2 = s[:, 1], s[:, 2], s[:, 3]
    pos, normal, tangent = s[:, 4:7], s[:, 7:10], s[:, 10:13]
    bitangent = xp.cross(normal, tangent)
    force_each = fn[:, None] * normal + ft1[:, None] * tangent + ft2[:, None] * bitangent
    force = xp.sum(force_each, axis=0)
    fn_pos = xp.maximum(fn, 0.0)
    total_fn = xp.sum(fn_pos)
    point = xp.sum(fn_pos[:, None] * pos, axis=0) / xp.maximum(total_fn, 1e-9)
    return ContactReading(force=force, point=point, normal_force=total_fn)


def no_contact(xp) -> ContactReading:
    """A reading with no contact (for perception-only callers, e.g. the real robot)."""
    z = xp.zeros(3)
    return ContactReading(force=z, point=z, normal_force=xp.zeros(()))


# --- Over a control step ---------------------------------------------------------------------
# A 20 Hz control step runs 10 physics substeps. A pusher moving at up to 0.4 m/s hits the
# object, the object slides ahead and the pusher catches up: sampled at the last substep alone,
# contact flickers (a scripted push read "no contact" on about half of its pushing steps, so
# Eq. 6 paid the reaching term for them). The reward therefore reads the contact *over the
# step*: the mean force and normal force over all substeps, and the normal-force-weighted
# mean contact point. "In contact" = touching in any substep.

class ContactSum(NamedTuple):
    """Running sums over substeps (same units as ContactReading, times substeps)."""

    force: object          # (3,) N, sum of per-substep total forces
    weighted_point: object  # (3,) N m, sum of normal force x contact point
    normal_force: object   # () N, sum of per-substep total normal forces
    count: object          # () substeps summed


def empty_sum(xp) -> ContactSum:
    z = xp.zeros(3)
    return ContactSum(force=z, weighted_point=z, normal_force=xp.zeros(()), count=xp.zeros(()))


def add(acc: ContactSum, reading: ContactReading) -> ContactSum:
    return ContactSum(force=acc.force + reading.force,
                      weighted_point=acc.weighted_point + reading.normal_force * reading.point,
                      normal_force=acc.normal_force + reading.normal_force,
                      count=acc.count + 1)


def step_mean(acc: ContactSum, xp) -> ContactReading:
    """The control step's contact reading: mean force and normal force, weighted mean point."""
    n = xp.maximum(acc.count, 1)
    return ContactReading(force=acc.force / n,
                          point=acc.weighted_point / xp.maximum(acc.normal_force, 1e-9),
                          normal_force=acc.normal_force / n)
