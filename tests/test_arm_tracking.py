"""The simulated arm does what the policy tells it: Cartesian goals streamed at the policy's
rate limits (2 cm, 0.1 rad per tick; yaws 0, +-0.75, +-1.5 rad) through the env's own IK and
motion generator (pushjax.arm_tracking). The full 100-goal set is bench/bench_tracking.py."""
import dataclasses

import numpy as np
import pytest

from pushjax import arm_tracking
from pushjax.config import EnvConfig
from pushjax.mjx_env import PushEnv
from pushjax.task_model import TaskModel
from pushjax.mujoco_env import MujocoPushEnv
from pushjax.scene import build_scene

N = 10


@pytest.fixture(scope="module")
def shipped():
    core = TaskModel(EnvConfig())
    return core, arm_tracking.make_trials(core, N, seed=0)


@pytest.fixture(scope="module")
def shipped_log(shipped):
    core, trials = shipped
    return arm_tracking.run_mujoco(core, trials)


def test_trials_cover_small_and_large_yaw_steps(shipped):
    _, trials = shipped
    starts = np.vstack([[0.5, 0.3, 0.0], trials.goals[:-1]])
    steps = np.abs(trials.goals[:, 2] - starts[:, 2])
    assert steps.min() <= 0.75 and steps.max() >= 2.25
    assert set(np.round(trials.goals[:, 2], 2)) == {0.0, 0.75, -0.75, 1.5, -1.5}


def test_every_goal_settles_within_1mm_and_half_a_degree_in_half_a_second(shipped, shipped_log):
    s = arm_tracking.summarize(shipped[1], shipped_log, 0.05)
    assert s["off_target"] == 0, s
    assert s["settled_xy_mm"]["max"] < 1.0 and s["settled_yaw_deg"]["max"] < 0.5
    assert s["settle_time_s"]["max"] <= 0.5


def test_the_pusher_holds_its_height_on_the_way(shipped_log):
    """Every substep of every trial (2 cm / 0.1 rad commands, all yaws) within 2 mm of the
    pusher height: it pushes at the height it was told, and would not strike a real table."""
    assert shipped_log.err_z_mm.max() < 2.0, shipped_log.err_z_mm.max()


def test_joints_limited_alone_leave_the_height(shipped):
    """The generator of every checkpoint before 2026-12-18 (shows the check above can fail)."""
    base = EnvConfig()
    cfg = dataclasses.replace(base, task=dataclasses.replace(base.task, servo_profile="velocity_acceleration"))
    core, trials = shipped
    log = arm_tracking.run_mujoco(TaskModel(cfg, core.scene), trials)
    assert log.err_z_mm.max() > 5.0


def test_no_torque_limit_chatter(shipped_log):
    assert int(shipped_log.limit_flips.sum()) == 0


def test_the_previous_arm_fails_the_same_check():
    """The gains before 2026-12-15 with targets applied as steps: chatter and goals missed.
    (Shows the checks above can fail.)"""
    import sys, pathlib
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "bench"))
    from bench_tracking import PREVIOUS_GAINS, set_gains

    base = EnvConfig()
    cfg = dataclasses.replace(base, task=dataclasses.replace(base.task, servo_profile="step"))
    scene = build_scene("block")
    set_gains(scene.model, scene.ids, PREVIOUS_GAINS)
    core = TaskModel(cfg, scene)
    trials = arm_tracking.make_trials(core, N, seed=0)
    log = arm_tracking.run_mujoco(core, trials)
    s = arm_tracking.summarize(trials, log, 0.05)
    assert s["force_limit_flips"] > 100 and s["off_target"] >= 1


def test_yaw_actions_deliver_at_least_90_percent_of_the_commanded_yaw(shipped):
    core, _ = shipped
    assert arm_tracking.yaw_delivery(lambda: MujocoPushEnv(EnvConfig(), core=core), 0.2) >= 0.90
    assert arm_tracking.yaw_delivery(lambda: MujocoPushEnv(EnvConfig(), core=core), -0.2) >= 0.90


def test_mjx_tracks_like_c_mujoco(shipped, shipped_log):
    core, trials = shipped
    sub = arm_tracking.Trials(trials.goals[:4], trials.q_start[:4], trials.commands[:, :4],
                              trials.arrive_tick[:4], trials.hold_ticks)
    log = arm_tracking.run_mjx(PushEnv(EnvConfig(), max_worlds=4), sub)
    np.testing.assert_allclose(log.err_mm, shipped_log.err_mm[:, :4], atol=0.05)
    np.testing.assert_allclose(log.err_deg, shipped_log.err_deg[:, :4], atol=0.05)
    np.testing.assert_allclose(log.err_z_mm, shipped_log.err_z_mm[:, :4], atol=0.05)
