"""The simulated arm's joint motion generator: IK joint targets -> a servo reference per substep.

A real Franka never applies a joint target as a step: its motion generators (libfranka,
franky) move the command within the published joint velocity and acceleration limits, and
its joint controller tracks that trajectory with velocity feed-forward. The simulated arm
does the same, once per physics substep: the position servos of ``mjcf/panda.xml`` track a
reference that moves toward the latest IK target. Profiles (``TaskConfig.servo_profile``):

* ``"synchronized"`` (default since 2026-12-18; ``advance_synchronized``): the same limits per
  joint, but every joint moves in step, on the straight joint-space line to the target, as the
  real robot's time-synchronized generator (franky's ``JointWaypointMotion``, Ruckig) makes all
  joints arrive together. Velocity feed-forward as below.
* ``"velocity_acceleration"`` (every checkpoint before 2026-12-18; ``advance``):
  |reference velocity| <= ``FRANKA_MAX_JOINT_VEL`` and |reference acceleration| <=
  ``FRANKA_MAX_JOINT_ACC`` per joint alone, braking early enough to stop on the target (a
  time-optimal second-order rate limiter per joint; in discrete time it overshoots a fixed
  target by < 1e-4 rad and settles on it). The actuators get ``q_ref + (kv/kp) v_ref``, i.e.
  the force ``kp (q_ref - q) + kv (v_ref - qdot)``: a PD tracking controller
  (``TaskModel.servo_substep``).
* ``"velocity"``: |reference velocity| <= ``FRANKA_MAX_JOINT_VEL`` only, no feed-forward (a
  velocity that jumps to its limit would kick the arm).
* ``"step"``: the target is applied at once (the arm before 2026-12-15).

Measured (bench/bench_tracking.py, BENCHMARKS.md "Arm tracking" and "The arm did not hold the
pusher's height"): with any limited profile every benchmark goal settles within 1 mm / 0.5 deg in <= 0.3 s with no
torque-limit chatter; the two with acceleration limits never touch a torque limit and deliver
more of each commanded increment (the policy's action moves the *measured* pose, paper Eq. 5,
so lag is lost motion): yaw actions of 0.2 deliver 106-108 %, x actions of 0.3 87-89 %
(velocity profile: 93 % and 72 %). Only the synchronized one holds the pusher's height on the
way: its worst height error per trial is <= 1.01 mm against up to 18 mm with each joint limited
alone (the fast joints arrive first and the path curves, in z as in xy).

Why a generator at all: fed as steps, a 2 cm / 0.1 rad command asked the servos for several
times their torque limit; clamped, with damping gains far above what a 5 ms step integrates
explicitly, the torque flipped between +limit and -limit every substep and the mean position
froze (a dead band the real arm does not have). ``mjcf/panda.xml``'s gains remove the chatter;
the generator keeps the commanded motion within Franka's limits.

The state is the reference position and velocity. Pure functions of arrays: ``xp`` is
``numpy`` (C MuJoCo, the simulated robot) or ``jax.numpy`` (MJX, under jit). Units: rad,
rad/s, rad/s^2, s.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

# Franka's joint limits, re-exported here for the generator's callers.
from pushjax.franka import FRANKA_MAX_JOINT_ACC, FRANKA_MAX_JOINT_TORQUE, FRANKA_MAX_JOINT_VEL  # noqa: F401

# The profiles above; TaskConfig.servo_profile takes one of them.
SERVO_PROFILES = ("velocity", "velocity_acceleration", "synchronized", "step")


class ServoReference(NamedTuple):
    """Reference joint positions (7,) rad and velocities (7,) rad/s."""

    position: object
    velocity: object


def at_rest(q, xp) -> ServoReference:
    """A reference holding ``q`` (a reset, or a stop)."""
    q = xp.asarray(q)
    return ServoReference(q, xp.zeros_like(q))


def _braking_speed(distance, ad, dt: float, xp):
    """The largest speed from which braking by ``ad`` (= acceleration * dt) per step of ``dt``
    still stops within ``distance``: the root of ``v dt / 2 + v^2 / (2 a) = distance``."""
    return ad * (xp.sqrt(0.25 + 2.0 * distance / (ad * dt)) - 0.5)


def advance(ref: ServoReference, q_target, dt: float, v_max, a_max, xp) -> ServoReference:
    """One substep of ``dt`` s toward ``q_target`` within ``v_max`` and ``a_max`` (per joint).

    ``a_max=None``: velocity limit only (the reference moves at up to ``v_max`` and lands on
    the target; its acceleration is bounded by the servo and the torque limits instead).

    The braking speed ``v_stop`` is the largest speed from which decelerating at ``a_max``
    in steps of ``dt`` still stops on the target: distance ``v dt / 2 + v^2 / (2 a)``. The
    velocity moves toward ``sign(e) min(v_max, v_stop, |e| / dt)`` by at most ``a_max dt``,
    so the acceleration limit holds exactly and the last steps land on the target.
    """
    v_max = xp.asarray(v_max)
    e = q_target - ref.position
    if a_max is None:
        step = xp.clip(e, -v_max * dt, v_max * dt)
        return ServoReference(ref.position + step, step / dt)
    a_max = xp.asarray(a_max)
    ad = a_max * dt
    v_stop = _braking_speed(xp.abs(e), ad, dt, xp)
    v_des = xp.sign(e) * xp.minimum(xp.minimum(v_max, v_stop), xp.abs(e) / dt)
    v = ref.velocity + xp.clip(v_des - ref.velocity, -ad, ad)
    position = ref.position + v * dt
    velocity = v
    return ServoReference(position, velocity)


def advance_synchronized(ref: ServoReference, q_target, dt: float, v_max, a_max, xp,
                         eps: float = 1e-9) -> ServoReference:
    """One substep of ``dt`` s toward ``q_target`` with every joint moving in step (per-joint
    ``v_max`` and ``a_max`` still hold): the reference moves along the straight joint-space line
    to the target, as a time-synchronized generator (franky / Ruckig) makes all joints arrive
    together. ``advance`` limits each joint alone, so fast joints arrive first and the pusher
    leaves its height on the way (up to 18 mm for 2 cm commands: BENCHMARKS.md "The arm did not
    hold the pusher's height").

    Along the unit direction ``u`` of the remaining error ``e`` the line's limits are the
    tightest joint's: speed ``min_j v_max_j / |u_j|``, acceleration ``a_line = min_j a_max_j /
    |u_j|``; the desired velocity is ``u`` times ``min(line speed, braking speed, |e| / dt)``
    (the braking speed of ``advance`` with ``a_line``). The velocity moves toward it by one
    common factor of the difference, the largest with every joint's change within
    ``a_max_j dt``, so from rest the motion stays on the line, and after a new target a
    velocity left over from the old one turns toward the new line within the acceleration
    limits. Lands on the target (the last step is ``e``).

    Known limit (review, 2026-12-18): ``s_stop`` assumes the velocity lies along ``u``; after a
    turn the common factor is held back by the sideways part, so the line brakes more slowly
    than ``a_line`` and a joint overshoots the new target more than ``advance``'s would: targets
    random-walking 0.03 rad per joint every 10 substeps, then held, overshoot the last one by a
    median 7.4 mrad (p95 24, max 41) against 0.05 (p95 0.8) per joint alone. It converges and
    stays within every limit; the pusher stayed within 1.01 mm of its height in the tracking
    trials (and within 1.0 mm in 10 of ft2's eval02 episodes at 1.5 cm). A variant that
    rate-limits the line speed and clips the velocity change per joint overshoots 0.02 mrad
    (p95 0.05) and is as straight from rest
    (NOTES.md, twenty-sixth session); not adopted yet: every synchronized-arm figure so far ran
    on this one."""
    v_max, a_max = xp.asarray(v_max), xp.asarray(a_max)
    e = q_target - ref.position                      # (..., 7): reductions over the last axis
    dist = xp.sqrt(xp.sum(e * e, axis=-1, keepdims=True))
    moving = dist > eps
    u = e / xp.where(moving, dist, 1.0)
    au = xp.maximum(xp.abs(u), eps)
    s_max = xp.min(v_max / au, axis=-1, keepdims=True)
    a_line = xp.min(a_max / au, axis=-1, keepdims=True)   # |u| = 1: some |u_j| >= 1/sqrt(7): finite
    ad = a_line * dt
    s_stop = _braking_speed(dist, ad, dt, xp)
    s_des = xp.where(moving, xp.minimum(xp.minimum(s_max, s_stop), dist / dt), 0.0)
    dv = s_des * u - ref.velocity
    k = xp.minimum(1.0, xp.min(a_max * dt / xp.maximum(xp.abs(dv), eps), axis=-1, keepdims=True))
    v = ref.velocity + k * dv
    return ServoReference(ref.position + v * dt, v)


def _floats(x) -> list:
    return x.tolist() if hasattr(x, "tolist") else [float(v) for v in x]


def advance_synchronized_one(ref: ServoReference, q_target, dt: float, v_max, a_max,
                             eps: float = 1e-9) -> ServoReference:
    """``advance_synchronized`` for one arm ((7,) arrays) in plain Python floats: the C MuJoCo
    path (one environment, every physics substep), where numpy's per-call overhead on 7-element
    arrays made the generator cost ~55 us a substep (~22 % of the control step's time); this
    costs about half of that (BENCHMARKS.md "A second stall trigger": +12 % control steps/s on
    that path). The same operations in the same order, so it agrees with
    ``advance_synchronized(..., numpy)`` to the last bit or so (tests/test_servo.py). A
    non-finite input goes to the array version (Python's ``min`` / ``max`` skip a NaN that
    numpy propagates), so NaNs spread as they always did."""
    p, v0 = _floats(ref.position), _floats(ref.velocity)
    vm, am = _floats(v_max), _floats(a_max)
    e = [t - q for t, q in zip(_floats(q_target), p)]
    dist = math.sqrt(sum(x * x for x in e))
    if not (math.isfinite(dist) and math.isfinite(sum(v0))):
        return advance_synchronized(ref, np.asarray(q_target, float), dt, v_max, a_max, np, eps)
    moving = dist > eps
    u = [x / (dist if moving else 1.0) for x in e]
    au = [max(abs(x), eps) for x in u]
    s_max = min(a / b for a, b in zip(vm, au))
    a_line = min(a / b for a, b in zip(am, au))
    ad = a_line * dt
    s_stop = _braking_speed(dist, ad, dt, math)  # math: sqrt on a float
    s_des = min(min(s_max, s_stop), dist / dt) if moving else 0.0
    dv = [s_des * ui - vi for ui, vi in zip(u, v0)]
    k = min(1.0, min(a * dt / max(abs(d), eps) for a, d in zip(am, dv)))
    v = [vi + k * d for vi, d in zip(v0, dv)]
    return ServoReference(np.array([pi + vi * dt for pi, vi in zip(p, v)]), np.array(v))
