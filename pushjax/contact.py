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
