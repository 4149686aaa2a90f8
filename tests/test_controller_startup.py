"""Real-robot controller: safe start-up (plan_to_pose) and robust reachability (step_to_pose).

Start-up: a joint-space move to the posture-regularized IK goal, within Franka's velocity and
acceleration limits per tick, ending on the ready pose's posture branch, each joint's travel
within TRAVEL_TOL_RAD of the simulation IK's (``pushjax.ik``) regularized solution's.
Reachability: no target reachable from the ready pose is reported unreachable after large
jumps; unreachable targets still raise a one-line ControllerError.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import pushjax.real.controller as controller_lib
from pushjax.config import TaskConfig
from pushjax.ik import PandaKinematics
from pushjax.real.controller import (READY_Q, CartesianController, ControllerConfig, ControllerError, same_branch,
                                     synchronized_trapezoid)
from pushjax.scene import build_scene

TASK = TaskConfig()
# Documented bound: each joint travels exactly |q_goal - q0| (a monotone joint-space line), and
# the goal lies within 0.011 rad of the simulation IK's regularized solution (measured over 50
# workspace targets); the test allows 0.03 rad per joint.
TRAVEL_TOL_RAD = 0.03
LIMIT_TOL = 1e-9                              # float slack on the per-tick limit checks
YAWS_RAD = (0.0, 0.75, -0.75, 1.5, -1.5)
SIM_BATCH = 40                                # the simulation IK's batch (jit) size
# The posture the old planner ended in from the ready pose (q1 -1.8 rad, q3 +2.4 rad).
FLIPPED_Q = np.array([-1.827, -0.874, 2.383, -1.983, 0.965, 2.445, 0.718])


def _workspace_targets(seed: int, n: int) -> list[tuple[float, float, float]]:
    """``n`` (x, y, theta) targets over the task's workspace, large jumps apart."""
    rng = np.random.default_rng(seed)
    return [(rng.uniform(0.35, 0.65), rng.uniform(-0.25, 0.35), float(rng.choice(YAWS_RAD))) for _ in range(n)]


@pytest.fixture(scope="module")
def ctrl():
    return CartesianController(task=TASK)


@pytest.fixture(scope="module")
def sim_ik():
    """The simulation's IK (JAX, null-space posture pull toward the ready pose) from the ready
    pose, batched: (positions (n, 3) m, world yaws (n,) rad) -> joint positions (n, 7) rad."""
    kin = PandaKinematics.from_model(build_scene("block").model)
    q_ready = jnp.asarray(READY_Q)
    solve = jax.jit(jax.vmap(lambda p, yaw: kin.solve(q_ready, p, yaw, q_ready, iterations=200)))

    def batched(p, yaw):                        # padded to one batch size: one compile
        n = len(p)
        p_pad = np.vstack([p, np.repeat(p[:1], SIM_BATCH - n, axis=0)])
        yaw_pad = np.concatenate([yaw, np.repeat(yaw[:1], SIM_BATCH - n)])
        return np.asarray(solve(jnp.asarray(p_pad), jnp.asarray(yaw_pad)), dtype=np.float64)[:n]
    return batched


def _start_pose(ctrl):
    return ctrl.target_pose((*TASK.pusher_start_xy_m, 0.0))


def _travel(q0, path) -> np.ndarray:
    """Per-joint travel (7,) rad along q0 -> path."""
    return np.abs(np.diff(np.vstack([q0, *path]), axis=0)).sum(axis=0)


@pytest.fixture(scope="module")
def random_moves(ctrl):
    """(q0, target position, target yaw, path): from reachable postures (pusher 5-20 cm above
    the table) to table-height workspace targets."""
    rng = np.random.default_rng(7)
    starts, goals = _workspace_targets(1, 8), _workspace_targets(2, 8)
    moves = []
    for s, g in zip(starts, goals):
        p0, R0 = ctrl.target_pose(s)
        p0[2] = rng.uniform(0.05, 0.20)
        q0 = ctrl.solve(READY_Q, p0, R0)
        p, R = ctrl.target_pose(g)
        moves.append((q0, p, g[2] + TASK.neutral_yaw_rad, ctrl.plan_to_pose(q0, p, R, max_ticks=400)))
    return moves


# --- start-up: branch, travel, limits --------------------------------------------------------

def test_plan_from_ready_ends_on_the_ready_branch(ctrl):
    path = ctrl.plan_to_pose(READY_Q, *_start_pose(ctrl), max_ticks=400)
    assert same_branch(path[-1], READY_Q)


def test_plan_from_ready_travel_within_bound_of_simulation_ik(ctrl, sim_ik):
    p, _ = _start_pose(ctrl)
    path = ctrl.plan_to_pose(READY_Q, *_start_pose(ctrl), max_ticks=400)
    q_sim = sim_ik(p[None], np.array([TASK.neutral_yaw_rad]))[0]
    assert np.all(_travel(READY_Q, path) <= np.abs(q_sim - READY_Q) + TRAVEL_TOL_RAD)


def test_plan_from_random_poses_travel_within_bound_of_simulation_ik(random_moves, sim_ik):
    q_sim = sim_ik(np.array([m[1] for m in random_moves]), np.array([m[2] for m in random_moves]))
    for (q0, _, _, path), q_ref in zip(random_moves, q_sim):
        assert np.all(_travel(q0, path) <= np.abs(q_ref - q0) + TRAVEL_TOL_RAD)


def test_plan_from_random_poses_ends_on_the_ready_branch(random_moves):
    assert all(same_branch(path[-1], READY_Q) for *_, path in random_moves)


def test_plan_reaches_the_pose(ctrl):
    p, R = _start_pose(ctrl)
    e_p, e_r = ctrl.pose_error(*ctrl.fk(ctrl.plan_to_pose(READY_Q, p, R, max_ticks=400)[-1]), p, R)
    assert e_p < 5e-4 and e_r < 5e-3


@pytest.mark.parametrize("scale", [1.0, 0.3])
def test_plan_respects_velocity_limits_per_tick(scale):
    c = CartesianController(task=TASK, config=ControllerConfig(velocity_scale=scale))
    path = c.plan_to_pose(READY_Q, *_start_pose(c), max_ticks=400)
    velocity = np.diff(np.vstack([READY_Q, *path]), axis=0) / c.config.dt
    assert np.all(np.abs(velocity) <= c.v_max + LIMIT_TOL)


@pytest.mark.parametrize("scale", [1.0, 0.3])
def test_plan_respects_acceleration_limits_per_tick(scale):
    c = CartesianController(task=TASK, config=ControllerConfig(acceleration_scale=scale))
    path = c.plan_to_pose(READY_Q, *_start_pose(c), max_ticks=400)
    q = np.vstack([READY_Q, READY_Q, *path, path[-1]])          # at rest before and after
    acceleration = np.diff(q, n=2, axis=0) / c.config.dt ** 2
    assert np.all(np.abs(acceleration) <= c.a_max + LIMIT_TOL)


def test_random_moves_respect_velocity_and_acceleration_limits(ctrl, random_moves):
    dt = ctrl.config.dt
    for q0, *_, path in random_moves:
        q = np.vstack([q0, q0, *path, path[-1]])
        assert np.all(np.abs(np.diff(q, axis=0)) <= ctrl.v_max * dt + LIMIT_TOL)
        assert np.all(np.abs(np.diff(q, n=2, axis=0)) <= ctrl.a_max * dt ** 2 + LIMIT_TOL)


def test_trapezoid_is_monotone_ends_on_the_goal_and_reaches_the_cap():
    v, a, dt = np.array(controller_lib.FRANKA_MAX_JOINT_VEL), np.array(controller_lib.FRANKA_MAX_JOINT_ACC), 0.05
    q0, q1 = np.zeros(7), np.array([2.0, -1.0, 0.5, 0.0, -0.2, 1.0, 3.0])
    path = synchronized_trapezoid(q0, q1, v, a, dt)
    steps = np.diff(np.vstack([q0, *path]), axis=0)
    assert np.array_equal(path[-1], q1)
    assert np.all(steps * np.sign(q1 - q0) >= -1e-12)                     # no joint turns back
    assert np.max(np.abs(steps) / (v * dt)) == pytest.approx(1.0, abs=1e-9)  # time-optimal: a cap binds


def test_plan_from_the_goal_is_short(ctrl):
    p, R = _start_pose(ctrl)
    q_goal = ctrl.plan_to_pose(READY_Q, p, R, max_ticks=400)[-1]
    assert len(ctrl.plan_to_pose(q_goal, p, R)) <= 2


# --- start-up: refusals ----------------------------------------------------------------------

def test_plan_refuses_a_flipped_start(ctrl):
    with pytest.raises(ControllerError, match="branch") as err:
        ctrl.plan_to_pose(FLIPPED_Q, *_start_pose(ctrl))
    assert "\n" not in str(err.value)


def test_plan_to_an_unreachable_pose_raises_one_line(ctrl):
    with pytest.raises(ControllerError, match="unreachable") as err:
        ctrl.plan_to_pose(READY_Q, *ctrl.target_pose((1.2, 0.0, 0.0)))
    assert "\n" not in str(err.value)


def test_plan_longer_than_max_ticks_raises(ctrl):
    with pytest.raises(ControllerError, match="max_ticks"):
        ctrl.plan_to_pose(READY_Q, *_start_pose(ctrl), max_ticks=3)


def test_plan_that_lowers_the_pusher_too_far_raises(ctrl, monkeypatch):
    # From the ready pose the line to the start pose never goes below the goal height, so
    # a zero allowance passes it; from a table-height pose across the workspace it dips.
    q0 = ctrl.solve(READY_Q, *ctrl.target_pose((0.35, -0.25, 1.5)))
    monkeypatch.setattr(controller_lib, "PLAN_MAX_DIP_M", 0.0)
    ctrl.plan_to_pose(READY_Q, *_start_pose(ctrl), max_ticks=400)
    with pytest.raises(ControllerError, match="lower the pusher"):
        ctrl.plan_to_pose(q0, *ctrl.target_pose((0.65, 0.35, -1.5)), max_ticks=400)


def test_branch_check_tells_the_flip_from_the_ready_pose():
    assert same_branch(READY_Q, READY_Q) and not same_branch(FLIPPED_Q, READY_Q)


# --- reachability ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def jump_targets(ctrl, sim_ik):
    """40 workspace targets, large jumps apart, each checked reachable from the ready pose by
    the simulation's IK (independent of the controller)."""
    targets = _workspace_targets(3, 40)
    poses = [ctrl.target_pose(t) for t in targets]
    q_sim = sim_ik(np.array([p for p, _ in poses]), np.array([t[2] + TASK.neutral_yaw_rad for t in targets]))
    for (p, R), q in zip(poses, q_sim):
        e_p, e_r = ctrl.pose_error(*ctrl.fk(q), p, R)
        assert e_p < ctrl.config.reach_tolerance_m and e_r < ctrl.config.reach_tolerance_rad
    return poses


def test_no_reachable_target_reported_unreachable_across_large_jumps(ctrl, jump_targets):
    q = READY_Q.copy()
    for p, R in jump_targets:                  # chase each target for a few ticks, then jump
        for _ in range(6):
            q = ctrl.step_to_pose(q, p, R)      # raises ControllerError on a false "unreachable"


def test_reachable_from_a_flipped_posture(ctrl, jump_targets):
    assert all(ctrl.reachable(FLIPPED_Q, p, R)[0] for p, R in jump_targets)


def test_step_to_an_unreachable_target_raises_one_line(ctrl):
    with pytest.raises(ControllerError, match="unreachable") as err:
        ctrl.step_to_pose(READY_Q, *ctrl.target_pose((1.2, 0.0, 0.0)))
    assert "\n" not in str(err.value)
