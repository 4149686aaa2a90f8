"""SimFranka (latency, noise, stop) and the FrankaRobot adapter's errors."""
import importlib.util

import numpy as np
import pytest

from pushjax.real.robot import FrankaRobot, Robot, RobotError, SimFranka


@pytest.fixture(scope="module")
def core():
    from pushjax.config import EnvConfig
    from pushjax.task_model import TaskModel
    return TaskModel(EnvConfig())   # shared: building one solves the home IK (seconds)


@pytest.fixture(scope="module")
def sim(core):
    return SimFranka(core=core)


def test_simfranka_is_a_robot(sim):
    assert isinstance(sim, Robot)
    assert sim.read_joints().shape == (7,)


def test_latency_delays_commands(core):
    r = SimFranka(core=core, latency_ticks=2)
    q0 = r.read_joints()
    q1 = q0 + np.array([0.05, 0, 0, 0, 0, 0, 0])
    r.command_joints(q1)
    assert np.allclose(r.joint_target, q0)         # tick 1: old target
    r.command_joints(q1)
    assert np.allclose(r.joint_target, q0)         # tick 2: old target
    r.command_joints(q1)
    assert np.allclose(r.joint_target, q1)         # tick 3: the first command arrives
    assert r.ticks == 3 and r.time == pytest.approx(0.15, abs=1e-9)


def test_zero_latency_applies_now(sim):
    sim.reset_to(sim.core.q_home)
    q1 = sim.read_joints() + 0.02
    sim.command_joints(q1)
    assert np.allclose(sim.joint_target, np.clip(q1, *sim.model.actuator_ctrlrange[sim.ids.arm_ctrl].T))
    assert np.all(np.abs(sim.read_joints() - q1) < np.abs(q1 - sim.core.q_home))  # and moves toward it


def test_joint_noise(core):
    r = SimFranka(core=core, joint_noise_std=0.01, seed=3)
    true = r.data.qpos[r.ids.arm_qpos_adr].copy()
    reads = np.array([r.read_joints() for _ in range(2000)])
    assert np.std(reads - true) == pytest.approx(0.01, rel=0.1)
    assert abs(np.mean(reads - true)) < 1e-3


def test_stop_holds_and_close(sim, core):
    sim.reset_to(sim.core.q_home)
    sim.command_joints(sim.read_joints() + 0.05)
    sim.stop()
    q = sim.read_joints()
    for _ in range(10):
        sim.step_tick()
    q10 = sim.read_joints()
    assert np.allclose(q10, q, atol=0.02)                          # halts near where it was stopped
    for _ in range(10):
        sim.step_tick()
    assert np.allclose(sim.read_joints(), q10, atol=0.01)           # and stays there
    r = SimFranka(core=core)
    r.close()
    with pytest.raises(RobotError):
        r.read_joints()


def test_bad_command(sim):
    with pytest.raises(RobotError, match="7 finite"):
        sim.command_joints([0.0] * 6)
    with pytest.raises(RobotError):
        SimFranka(core=sim.core, latency_ticks=-1)


@pytest.mark.skipif(importlib.util.find_spec("franky") is not None, reason="franky is installed")
def test_franka_without_franky_names_the_extra():
    with pytest.raises(RobotError, match=r"pip install pushjax\[franka\]"):
        FrankaRobot("172.16.0.2")


def test_episode_resets_solve_the_start_pose_with_one_compiled_program(core, count_compiles):
    """Eager IK compiled (and kept) a new program per episode; now every reset reuses them."""
    import jax

    r = SimFranka(core=core)
    r.reset_episode(jax.random.PRNGKey(0))
    core.start_q(np.zeros(2))
    with count_compiles() as compiled:
        for i in range(1, 4):
            p = r.reset_episode(jax.random.PRNGKey(i))
            np.testing.assert_allclose(r.read_joints(), np.asarray(core.start_q(np.asarray(p.pusher_xy))), atol=1e-5)
    assert compiled[0] == 0
