"""mink Cartesian controller: parity with the simulation's JAX IK, limits, errors."""
import math

import jax.numpy as jnp
import numpy as np

from pushjax import task as task_lib
from pushjax.geometry import down_rotation
import pytest

from pushjax.config import MJCF_DIR, TaskConfig
from pushjax.ik import PandaKinematics
from pushjax.real.controller import (FRANKA_MAX_JOINT_VEL, READY_Q, CartesianController, ControllerConfig,
                                     ControllerError, load_arm_model)
from pushjax.scene import build_scene


@pytest.fixture(scope="module")
def ctrl():
    return CartesianController()


@pytest.fixture(scope="module")
def kin():
    import jax
    k = PandaKinematics.from_model(build_scene("block").model)
    solve = jax.jit(lambda q0, p, yaw, qh: k.solve(q0, p, yaw, qh, iterations=60))
    return k, solve


def _rot_err(Ra, Rb):
    return math.acos(min(1.0, max(-1.0, (np.trace(Ra.T @ Rb) - 1) / 2)))


@pytest.mark.parametrize("target,yaw", [((0.5, 0.3, 0.015), 0.0), ((0.45, -0.1, 0.015), 0.5),
                                        ((0.62, 0.1, 0.015), -0.8), ((0.35, 0.2, 0.05), 1.2)])
def test_solve_matches_jax_ik(ctrl, kin, target, yaw):
    q_mink = ctrl.solve(READY_Q, np.array(target), down_rotation(yaw, np))   # converged IK (numpy port)
    kin, solve = kin
    q_jax = np.asarray(solve(jnp.asarray(READY_Q), jnp.asarray(target), yaw, jnp.asarray(READY_Q)))
    p_m, R_m = ctrl.fk(q_mink)
    p_j, R_j = (np.asarray(a) for a in kin.fk(jnp.asarray(q_jax)))
    assert np.linalg.norm(p_m - p_j) < 0.002
    assert _rot_err(R_m, R_j) < 0.01
    assert np.linalg.norm(p_m - np.array(target)) < 1e-3


def test_fk_matches_jax(ctrl, kin):
    kin, _ = kin
    q = READY_Q + np.array([0.1, 0.2, -0.1, 0.3, 0.1, -0.2, 0.4])
    p, R = ctrl.fk(q)
    pj, Rj = (np.asarray(a) for a in kin.fk(jnp.asarray(q)))
    assert np.allclose(p, pj, atol=1e-5) and np.allclose(R, Rj, atol=1e-5)


@pytest.mark.parametrize("scale", [1.0, 0.2])
def test_controller_respects_limits_and_holds_height(scale):
    task = TaskConfig()
    c = CartesianController(config=ControllerConfig(velocity_scale=scale))
    vmax = np.array(FRANKA_MAX_JOINT_VEL) * scale
    q = c.solve(READY_Q, np.array([0.5, 0.3, task.pusher_height_m]), down_rotation(0.0, np))
    for k in range(40):
        action = np.array([np.sin(k), -1.0, np.cos(k)])
        ee = task_lib.ee_target(c.view(q, (0.0, 0.0), (0.0, 0.0), 0.0), action, task, np)  # as the deploy loop
        q_new = c.step_to_pose(q, *c.target_pose(ee))
        assert np.all(np.abs(q_new - q) <= vmax * c.config.dt + 1e-9)
        assert np.all(q_new >= c.q_lower - 1e-9) and np.all(q_new <= c.q_upper + 1e-9)
        q = q_new
    p, R = c.fk(q)
    assert abs(p[2] - task.pusher_height_m) < 0.002               # height held
    assert abs(R[2, 2] + 1.0) < 1e-3                                # pointing straight down: no roll/pitch


def test_velocity_cap_binds_on_a_big_jump():
    c = CartesianController(config=ControllerConfig(velocity_scale=0.1))
    q0 = c.solve(READY_Q, np.array([0.5, 0.3, 0.015]), down_rotation(0.0, np))
    q1 = c.step_to_pose(q0, np.array([0.5, -0.1, 0.015]), down_rotation(0.0, np))   # 40 cm away: lags, no error
    assert np.max(np.abs(q1 - q0) / (c.v_max * c.config.dt)) == pytest.approx(1.0, abs=1e-6)


def test_unreachable_target_raises(ctrl):
    q0 = ctrl.solve(READY_Q, np.array([0.5, 0.3, 0.015]), down_rotation(0.0, np))
    with pytest.raises(ControllerError, match="unreachable"):
        ctrl.step_to_pose(q0, np.array([1.3, 0.0, 0.015]), down_rotation(0.0, np))
    with pytest.raises(ControllerError, match="unreachable"):
        ctrl.plan_to_pose(q0, np.array([0.0, 0.0, -0.5]), down_rotation(0.0, np))


def test_any_panda_mjcf_with_other_joints(tmp_path):
    # The full scene (object free joint, actuators, sensors) prunes to the arm.
    m = load_arm_model(MJCF_DIR / "scene.xml")
    assert m.nq == 7
    c = CartesianController(MJCF_DIR / "scene.xml")
    p, _ = c.fk(READY_Q)
    assert np.allclose(p, CartesianController().fk(READY_Q)[0], atol=1e-9)


def test_bad_mjcf_gives_clear_error(tmp_path):
    bad = tmp_path / "arm.xml"
    bad.write_text("<mujoco><worldbody><body><joint name='joint1'/><geom size='0.1'/></body></worldbody></mujoco>")
    with pytest.raises(ControllerError, match="joint1..joint7"):
        load_arm_model(bad)
    with pytest.raises(ControllerError, match="does not exist"):
        load_arm_model(tmp_path / "missing.xml")


def test_view_carries_the_tag_yaw_into_an_object_yaw_observation(ctrl):
    task = TaskConfig(randomize_target=True, observe_object_yaw=True)
    v = ctrl.view(READY_Q, (0.5, 0.15), (0.5, -0.1), object_yaw=-2.2)
    obs = task_lib.observe(v, task, np)
    assert obs.shape == (11,)
    np.testing.assert_allclose(obs[9:], [math.cos(-2.2), math.sin(-2.2)], atol=1e-12)
