import numpy as np
from pushjax.servo import ServoReference

def advance_synchronized_v2(ref, q_target, dt, v_max, a_max, xp, eps=1e-9):
    """Line speed rate-limited at a_line toward min(s_max, s_stop, dist/dt); the velocity moves
    toward that line velocity by a per-joint clip of a_max dt (sideways left-over cancelled per joint)."""
    v_max, a_max = xp.asarray(v_max), xp.asarray(a_max)
    e = q_target - ref.position
    dist = xp.sqrt(xp.sum(e * e, axis=-1, keepdims=True))
    moving = dist > eps
    u = e / xp.where(moving, dist, 1.0)
    au = xp.maximum(xp.abs(u), eps)
    s_max = xp.min(v_max / au, axis=-1, keepdims=True)
    a_line = xp.min(a_max / au, axis=-1, keepdims=True)
    ad = a_line * dt
    s_stop = ad * (xp.sqrt(0.25 + 2.0 * dist / (ad * dt)) - 0.5)
    s_des = xp.where(moving, xp.minimum(xp.minimum(s_max, s_stop), dist / dt), 0.0)
    s_now = xp.sum(ref.velocity * u, axis=-1, keepdims=True)
    s_next = s_now + xp.clip(s_des - s_now, -ad, ad)
    v = ref.velocity + xp.clip(s_next * u - ref.velocity, -a_max * dt, a_max * dt)
    return ServoReference(ref.position + v * dt, v)
