"""The pushing task itself, independent of any simulator (paper sections 3.2-3.3).

**Task.** A Franka Panda whose closed hand is the pusher must reach an object on the table
and push it until its centre of mass is within ``success_radius_m`` (2 cm) of a target.

**Randomizations** (every episode, Table 1; ``pushjax.randomization``): object mass
U(0.2, 0.5) kg, friction U(0.5, 1.0), position x U(0.45, 0.55) m, y U(0.10, 0.20) m,
yaw U(-0.15, 0.15) rad; optionally the target.

**Success**: object CoM within 2 cm (xy) of the target -> termination.
**Failure**: object CoM leaves the object workspace box -> termination with
``failure_penalty``. **Truncation**: ``max_steps`` control steps (Brax's EpisodeWrapper
marks it in ``info['truncation']``; pushjax's learner bootstraps through it from the episode's
true last observation, Brax's ``sac.train`` drops those transitions from its critic loss).

Everything here is a pure function of a small ``TaskView`` of the state and works with
``numpy`` (C MuJoCo evaluation, the real robot) and ``jax.numpy`` (MJX training under jit):
pass the array module as ``xp``. One definition for every backend.
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from pushjax import footprint
from pushjax.config import TaskConfig
from pushjax.contact import ContactReading
from pushjax.geometry import tilt_of, yaw_of

# An object whose body z axis leans more than this (rad) from the vertical has toppled: it lies
# on a side face (the eval set's 2.3 cm sliver eval02 does when pushed across its thin side; its
# yaw reads as noise then). A diagnostic (evaluation's "toppled" count), not a termination: a
# lying object can still be pushed to the target.
TOPPLED_TILT_RAD = math.pi / 4  # 45 deg


class TaskView(NamedTuple):
    """What the task reads from the world. Base frame, metres, radians."""

    pusher_xy: object     # (2,) pusher site (TCP) position
    pusher_yaw: object    # () end-effector yaw relative to the neutral hand yaw
    object_xy: object     # (2,) object centre of mass
    target_xy: object     # (2,) target position
    contact: ContactReading
    object_yaw: object = 0.0  # () rad, heading of the object's body x axis (observe_object_yaw)
    # (K,) m, the shape descriptor (observe_object_shape; pushjax.footprint.support), else None
    object_shape: object = None
    object_tilt: object = 0.0  # () rad, the object's body z axis from the vertical (TOPPLED_TILT_RAD)


def view_from_data(data, ids, target_xy, task: TaskConfig, contact: ContactReading, xp) -> TaskView:
    """Build the view from an ``mujoco.MjData`` or ``mjx.Data`` (same field names)."""
    site = ids.pusher_site
    xmat = xp.reshape(data.site_xmat[site], (3, 3))
    R_object = xp.reshape(data.xmat[ids.object_body], (3, 3))
    object_yaw = yaw_of(R_object, xp)
    shape = (footprint.support(ids.footprint_xy, object_yaw, task.observe_object_shape, xp)
             if task.observe_object_shape else None)
    # Copies: numpy slices of MjData are views that the next mj_step would overwrite, which
    # made the previous step's view alias the current one (Eq. 7 never saw progress).
    return TaskView(
        pusher_xy=xp.array(data.site_xpos[site, :2]),
        pusher_yaw=yaw_of(xmat, xp) - task.neutral_yaw_rad,  # a down-pointing frame's yaw
        object_xy=xp.array(data.xipos[ids.object_body, :2]),
        target_xy=target_xy,
        contact=contact,
        object_yaw=object_yaw,
        object_shape=shape,
        object_tilt=tilt_of(R_object, xp),
    )


def toppled(view: TaskView):
    """Whether the object lies on a side face (tilt > TOPPLED_TILT_RAD); numpy or jax bool."""
    return view.object_tilt > TOPPLED_TILT_RAD


# --- Observation (Eq. 4) -----------------------------------------------------------------

def observe(view: TaskView, task: TaskConfig, xp):
    """``[d1, d2, theta, px, py, ex, ey]`` (+ ``[tx, ty]`` when the target is randomized,
    + ``[cos psi, sin psi]`` of the object's yaw with ``observe_object_yaw``, + K support
    distances of its footprint with ``observe_object_shape = K``)."""
    d1 = xp.linalg.norm(view.object_xy - view.pusher_xy)
    d2 = xp.linalg.norm(view.target_xy - view.object_xy)
    parts = [xp.stack([d1, d2, view.pusher_yaw]), view.object_xy, view.pusher_xy]
    if task.randomize_target:
        parts.append(view.target_xy)
    if task.observe_object_yaw:
        psi = xp.asarray(view.object_yaw)
        parts.append(xp.stack([xp.cos(psi), xp.sin(psi)]))
    if task.observe_object_shape:
        if view.object_shape is None:
            raise ValueError("the task observes the object's shape but the view has none (TaskView.object_shape)")
        parts.append(xp.asarray(view.object_shape, dtype=xp.asarray(view.object_xy).dtype))
    return xp.concatenate(parts)


OBSERVATION_NAMES = ("d1", "d2", "theta", "px", "py", "ex", "ey")


def observation_names(task: TaskConfig) -> tuple[str, ...]:
    return (OBSERVATION_NAMES + (("tx", "ty") if task.randomize_target else ())
            + (("cos_psi", "sin_psi") if task.observe_object_yaw else ())
            + tuple(f"shape_{k}" for k in range(task.observe_object_shape)))


# --- Contact geometry (Fig. 4) -------------------------------------------------------------

class ContactGeometry(NamedTuple):
    in_contact: object   # () bool
    theta: object        # () rad in [0, pi]: force direction vs object->target line
    d3: object           # () m: lever arm of the force about the object's CoM


def _cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


def contact_geometry(view: TaskView, task: TaskConfig, xp) -> ContactGeometry:
    """theta and d3 of paper Eq. 6 from the pusher's total contact force (table plane)."""
    f_xy = view.contact.force[:2]
    f_norm = xp.linalg.norm(f_xy)
    in_contact = (view.contact.normal_force > task.contact_force_threshold_n) & (
        f_norm > task.contact_force_threshold_n)
    u = f_xy / xp.maximum(f_norm, 1e-9)
    to_target = view.target_xy - view.object_xy
    theta = xp.arctan2(xp.abs(_cross2(u, to_target)), xp.sum(u * to_target))
    d3 = xp.abs(_cross2(u, view.object_xy - view.contact.point[:2]))
    zero = xp.zeros(())
    return ContactGeometry(in_contact=in_contact,
                           theta=xp.where(in_contact, theta, zero),
                           d3=xp.where(in_contact, d3, zero))


# --- Rewards (Eq. 6 and Eq. 7) -------------------------------------------------------------
# Each reward is a dict of named terms; the step reward is their sum. Every term is logged.

def contact_reward_terms(view: TaskView, prev_view: TaskView, geom: ContactGeometry,
                         task: TaskConfig, xp) -> dict:
    """Paper Eq. 6. In contact: -theta - lambda*d3. Otherwise exp(-d) - 2.

    The paper writes d3 in the no-contact branch, where the lever arm is undefined; we use
    the pusher-object distance d1 (m), which draws the pusher to the object as intended.
    With ``task.contact_reward_floor`` set, the contact branch is raised to at least that value
    (the raise is the ``contact_floor`` term, so the paper's two terms stay as they are).
    """
    d1 = xp.linalg.norm(view.object_xy - view.pusher_xy)
    c = geom.in_contact
    zero = xp.zeros(())
    terms = {
        "push_angle": xp.where(c, -geom.theta, zero),
        "push_lever": xp.where(c, -task.contact_lambda * geom.d3, zero),
        "reach": xp.where(c, zero, xp.exp(-d1) - 2.0),
    }
    if task.contact_reward_floor is not None:
        raw = terms["push_angle"] + terms["push_lever"]
        terms["contact_floor"] = xp.where(c, xp.maximum(task.contact_reward_floor - raw, zero), zero)
    return terms


BASELINE_PROGRESS_EPS_M = 1e-4  # d2 must shrink by 0.1 mm to count: ignores resting jitter


def baseline_reward_terms(view: TaskView, prev_view: TaskView, geom: ContactGeometry,
                          task: TaskConfig, xp) -> dict:
    """Paper Eq. 7. 1 if the object got closer to the target this step, else exp(-d) - 2.

    As in Eq. 6, the ``d3`` of the paper's second branch is read as d1.
    """
    d1 = xp.linalg.norm(view.object_xy - view.pusher_xy)
    d2 = xp.linalg.norm(view.target_xy - view.object_xy)
    d2_prev = xp.linalg.norm(prev_view.target_xy - prev_view.object_xy)
    closer = (d2 - d2_prev) < -BASELINE_PROGRESS_EPS_M
    zero = xp.zeros(())
    return {
        "progress": xp.where(closer, 1.0 + zero, zero),
        "reach": xp.where(closer, zero, xp.exp(-d1) - 2.0),
    }


REWARDS: dict[str, Callable] = {"contact": contact_reward_terms, "baseline": baseline_reward_terms}


# --- Termination ---------------------------------------------------------------------------

class Outcome(NamedTuple):
    success: object   # () bool
    failure: object   # () bool
    d2: object        # () m


def in_object_workspace(object_xy, task: TaskConfig):
    """Whether the object CoM xy (m, base frame) is inside the object workspace box (leaving
    it is a failure termination; the robot loop stops on it too). Works on numpy and jax."""
    x, y = object_xy[0], object_xy[1]
    return ((x >= task.object_x_range_m[0]) & (x <= task.object_x_range_m[1])
            & (y >= task.object_y_range_m[0]) & (y <= task.object_y_range_m[1]))


def outcome(view: TaskView, task: TaskConfig, xp) -> Outcome:
    d2 = xp.linalg.norm(view.target_xy - view.object_xy)
    inside = in_object_workspace(view.object_xy, task)
    success = d2 < task.success_radius_m - task.success_margin_m  # margin: training only (TaskConfig)
    return Outcome(success=success, failure=(~inside) & (~success), d2=d2)


def terminal_terms(out: Outcome, task: TaskConfig, xp) -> dict:
    zero = xp.zeros(())
    return {
        "failure": xp.where(out.failure, task.failure_penalty + zero, zero),
        "success": xp.where(out.success, task.success_bonus + zero, zero),
    }


def shaping_terms(view: TaskView, prev_view: TaskView, out: Outcome, task: TaskConfig, xp) -> dict:
    """Potential-based terms k * (d_prev - gamma * d), with d -> 0 at a termination
    (Phi(terminal) = 0): ``shaping`` on the object-target distance d2
    (``progress_shaping_per_m``), ``reach_shaping`` on the pusher-object distance d1
    (``reach_shaping_per_m``). Each is absent when its k is 0 (the paper)."""
    terminal = out.success | out.failure

    def step(k, d_prev, d):  # k (Phi(s) - gamma Phi(s')) with Phi = -k d, and Phi(terminal) = 0
        return k * (d_prev - task.shaping_discount * xp.where(terminal, xp.zeros(()), d))

    terms = {}  # "shaping" (not "progress_shaping"): the name earlier runs' logs use
    if task.progress_shaping_per_m:
        terms["shaping"] = step(task.progress_shaping_per_m,
                                xp.linalg.norm(prev_view.target_xy - prev_view.object_xy), out.d2)
    if task.reach_shaping_per_m:
        terms["reach_shaping"] = step(task.reach_shaping_per_m,
                                      xp.linalg.norm(prev_view.object_xy - prev_view.pusher_xy),
                                      xp.linalg.norm(view.object_xy - view.pusher_xy))
    return terms


class StepResult(NamedTuple):
    reward: object
    terms: dict
    geometry: ContactGeometry
    outcome: Outcome


def evaluate_step(view: TaskView, prev_view: TaskView, task: TaskConfig, xp) -> StepResult:
    """Reward, its terms, contact geometry and outcome of one control step."""
    geom = contact_geometry(view, task, xp)
    out = outcome(view, task, xp)
    terms = dict(REWARDS[task.reward](view, prev_view, geom, task, xp))
    terms.update(terminal_terms(out, task, xp))
    terms.update(shaping_terms(view, prev_view, out, task, xp))
    reward = sum(terms.values())
    return StepResult(reward=reward, terms=terms, geometry=geom, outcome=out)


# --- Action (Eq. 5) ------------------------------------------------------------------------

def ee_target(view: TaskView, action, task: TaskConfig, xp):
    """Next end-effector target (x, y, yaw-relative-to-neutral) from the current pose and a
    normalized action in [-1, 1]^3, clipped to the end-effector workspace and yaw limit."""
    a = xp.clip(action, -1.0, 1.0)
    x = xp.clip(view.pusher_xy[0] + a[0] * task.max_dxy_m, *task.ee_x_range_m)
    y = xp.clip(view.pusher_xy[1] + a[1] * task.max_dxy_m, *task.ee_y_range_m)
    yaw = xp.clip(view.pusher_yaw + a[2] * task.max_dyaw_rad, -task.yaw_limit_rad, task.yaw_limit_rad)
    return xp.stack([x, y, yaw])
