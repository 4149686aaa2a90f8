"""The scripted reference pusher (no learning).

Move to a stand-off point behind the object on the object->target line, then push along
that line through the object's centre, steering back onto the line as the object turns;
keep the hand's yaw at neutral. It reads only the observation (Eq. 4) and the target, so it
runs on every backend (numpy or jax.numpy as ``xp``) and is a reference row in evaluations:
it proves the task is solvable with the chosen step limit and action scale.
"""
from __future__ import annotations

from pushjax.config import TaskConfig

STANDOFF_M = 0.075      # approach point distance behind the object's centre
ALIGN_TOL_M = 0.012     # lateral error below which the push starts
STEER_GAIN = 3.0        # lateral correction while pushing (per unit lateral error / dxy)


def scripted_action(obs, target_xy, task: TaskConfig, xp):
    """Action in [-1, 1]^3 for one observation ``[d1, d2, theta, px, py, ex, ey, ...]``."""
    theta = obs[2]
    obj = obs[3:5]
    pusher = obs[5:7]
    to_target = target_xy - obj
    u = to_target / xp.maximum(xp.linalg.norm(to_target), 1e-6)
    n = xp.stack([-u[1], u[0]])
    rel = pusher - obj
    lateral = xp.sum(rel * n)
    along = xp.sum(rel * u)                     # < 0: pusher is behind the object
    behind_point = obj - u * STANDOFF_M
    # Approach: go to the stand-off point; when beside the object, first back off along -u.
    to_behind = behind_point - pusher
    beside = (along > -STANDOFF_M * 0.6) & (xp.abs(lateral) > ALIGN_TOL_M)
    approach = xp.where(beside, -u + 0.3 * xp.sign(lateral + 1e-9) * n, to_behind / task.max_dxy_m)
    aligned = (xp.abs(lateral) < ALIGN_TOL_M) & (along < 0.0)
    push = u - STEER_GAIN * lateral / 0.05 * n
    move = xp.where(aligned, push, approach)
    move = move / xp.maximum(xp.max(xp.abs(move)), 1.0)
    dyaw = xp.clip(-theta / task.max_dyaw_rad, -1.0, 1.0)
    return xp.concatenate([move, xp.stack([dyaw])])
