"""JAX IK: exact forward kinematics, and joint targets that the position servos hold within
5 mm of the commanded pusher pose under gravity (C MuJoCo physics)."""
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from pushjax.ik import PandaKinematics


def test_fk_matches_mujoco(c_env):
    m, ids = c_env.model, c_env.core.ids
    d = mujoco.MjData(m)
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.8, 0.7])
    d.qpos[ids.arm_qpos_adr] = q
    mujoco.mj_forward(m, d)
    p, R = jax.jit(c_env.core.kin.fk)(jnp.asarray(q))
    assert np.allclose(p, d.site_xpos[ids.pusher_site], atol=1e-5)
    assert np.allclose(np.asarray(R).ravel(), d.site_xmat[ids.pusher_site], atol=1e-5)


@pytest.mark.parametrize("target", [(0.5, 0.30, 0.0), (0.45, 0.1, 0.4), (0.65, -0.2, -0.5), (0.35, 0.35, 1.0)])
def test_servos_hold_ik_targets_within_5mm(c_env, target):
    env = c_env
    m, ids, core = env.model, env.core.ids, env.core
    d = mujoco.MjData(m)
    q0 = jnp.asarray(core.q_home)
    ee = jnp.asarray(target, jnp.float32)
    q = q0
    for _ in range(20):  # walk there in control-step-sized IK calls, as the env does
        q = env._ik(q, ee)
    d.qpos[ids.arm_qpos_adr] = core.q_home
    d.ctrl[ids.arm_ctrl] = np.asarray(q)
    for _ in range(400):  # 2 s
        mujoco.mj_step(m, d)
    pos_err = np.linalg.norm(d.site_xpos[ids.pusher_site] - np.array([target[0], target[1], core.task_cfg.pusher_height_m]))
    assert pos_err < 0.005
    R = d.site_xmat[ids.pusher_site].reshape(3, 3)
    assert R[2, 2] == pytest.approx(-1.0, abs=1e-2)  # pointing down: roll, pitch held
    assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(target[2], abs=0.03)  # wrist servo sag ~1 deg


def test_ik_error_for_a_model_without_pusher():
    from pushjax.ik import IKError
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><joint name='joint1'/><geom size='.1'/></body></worldbody></mujoco>")
    with pytest.raises(IKError):
        PandaKinematics.from_model(m)


def test_arm_stays_within_joint_limits_without_limit_rows(c_env):
    """mjcf/arena.xml disables the joint-limit constraint rows (faster MJX); that is safe only
    because every IK target is clipped to the limits and the servos do not overshoot. Drive the
    pusher at the workspace corners with extreme yaw targets, through the motion generator the
    environments use, and check the simulated joints."""
    from pushjax import servo
    env = c_env
    m, ids, core = env.model, env.core.ids, env.core
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_LIMIT  # the rows really are off
    lo, hi = m.jnt_range[:7, 0], m.jnt_range[:7, 1]
    d = mujoco.MjData(m)
    d.qpos[ids.arm_qpos_adr] = core.q_home
    q = jnp.asarray(core.q_home)
    ref = servo.at_rest(core.q_home, np)
    worst = 0.0
    for target in [(0.8, 0.5, 3.0), (0.2, -0.5, -3.0), (0.9, -0.6, 2.5), (0.3, 0.6, -2.5)]:
        for _ in range(20):
            q = env._ik(q, jnp.asarray(target, jnp.float32))
            qn = np.asarray(q)
            assert np.all(qn >= lo - 1e-6) and np.all(qn <= hi + 1e-6)  # targets inside the limits
            for _ in range(10):
                ref, d.ctrl[ids.arm_ctrl] = core.servo_substep(ref, qn.astype(np.float64), np)
                mujoco.mj_step(m, d)
                qa = d.qpos[ids.arm_qpos_adr]
                worst = max(worst, float(np.max(np.maximum(lo - qa, qa - hi))))
    assert worst < 0.01  # rad: the simulated joints never pass a limit by more than ~0.6 deg
