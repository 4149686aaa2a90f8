"""The joint motion generator (pushjax.servo) and the servo gains of mjcf/panda.xml."""
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from pushjax import servo

V = np.asarray(servo.FRANKA_MAX_JOINT_VEL)
A = np.asarray(servo.FRANKA_MAX_JOINT_ACC)
DT = 0.005


def _run(target, a_max, steps=400, xp=np, ref=None, advance=servo.advance):
    """Positions and velocities (steps + 1, 7) of ``advance`` from ``ref`` (default: at rest at 0)."""
    ref = ref or servo.at_rest(xp.zeros(7), xp)
    pos, vel = [np.asarray(ref.position)], [np.asarray(ref.velocity)]
    for _ in range(steps):
        ref = advance(ref, xp.asarray(target), DT, V, a_max, xp)
        pos.append(np.asarray(ref.position))
        vel.append(np.asarray(ref.velocity))
    return np.array(pos), np.array(vel)


@pytest.mark.parametrize("distance", [0.001, 0.021, 0.3, 2.0])
def test_velocity_profile_respects_franka_velocity_limits_and_lands(distance):
    target = np.array([distance, -distance, distance, -distance, distance, -distance, distance])
    pos, vel = _run(target, None)
    assert np.all(np.abs(np.diff(pos, axis=0)) <= V * DT + 1e-12)
    np.testing.assert_allclose(pos[-1], target, atol=1e-12)
    assert np.all(np.abs(pos - 0) <= np.abs(target) + 1e-12)  # never beyond the target


@pytest.mark.parametrize("distance", [0.001, 0.021, 0.3, 2.0])
def test_acceleration_profile_respects_both_limits_and_settles(distance):
    target = np.full(7, distance)
    pos, vel = _run(target, A)
    acc = np.diff(vel, axis=0) / DT
    assert np.all(np.abs(vel) <= V + 1e-9)
    assert np.all(np.abs(acc) <= A * (1 + 1e-9))
    assert np.max(pos - target) < 1e-4          # overshoot bound stated in the docstring
    np.testing.assert_allclose(pos[-1], target, atol=1e-9)


def test_acceleration_profile_is_time_optimal_for_a_long_move():
    # 2 rad on joint 1 (2.175 rad/s, 15 rad/s^2): accelerate 0.145 s, cruise, brake: ~1.06 s.
    pos, _ = _run(np.full(7, 2.0), A)
    arrive = np.argmax(np.abs(pos[:, 0] - 2.0) < 1e-6) * DT
    assert 2.0 / 2.175 + 2.175 / 15 - 0.01 <= arrive <= 2.0 / 2.175 + 2.175 / 15 + 0.03


def test_numpy_and_jax_agree():
    target = np.array([0.3, -0.02, 0.5, -1.0, 0.01, 0.2, -0.4])
    for a_max in (None, A):
        p_np, _ = _run(target, a_max, steps=60)
        p_jx, _ = _run(target, a_max, steps=60, xp=jnp)
        np.testing.assert_allclose(p_np, p_jx, atol=2e-5)


def test_servo_damping_is_integrable_at_every_workspace_posture():
    """kv * h / I < 1 for every arm joint at the IK postures of a grid over the end-effector
    workspace (all yaws) and at the ready pose: a servo clamped at its force limit cannot jump
    across its unclamped band in one step (the cause of the old chatter, which needs > 2)."""
    import jax
    from pushjax.config import EnvConfig
    from pushjax.task_model import READY_Q, TaskModel

    core = TaskModel(EnvConfig())
    m, ids, t = core.scene.model, core.ids, core.task_cfg
    solve = jax.jit(jax.vmap(lambda p, yaw: core.kin.solve(jnp.asarray(core.q_home), p, yaw,
                                                           jnp.asarray(core.q_home), iterations=100)))
    xs, ys, yaws = np.meshgrid(np.linspace(*t.ee_x_range_m, 5), np.linspace(*t.ee_y_range_m, 5),
                               np.linspace(-t.yaw_limit_rad, t.yaw_limit_rad, 5))
    p = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, t.pusher_height_m)], 1)
    postures = np.vstack([np.asarray(solve(jnp.asarray(p), jnp.asarray(yaws.ravel()))), READY_Q])
    d = mujoco.MjData(m)
    M = np.zeros((m.nv, m.nv))
    kv = -m.actuator_biasprm[ids.arm_ctrl, 2]
    worst = np.zeros(7)
    for q in postures:
        d.qpos[ids.arm_qpos_adr] = q
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        worst = np.maximum(worst, kv * m.opt.timestep / np.diag(M)[ids.arm_dof_adr])
    assert np.all(worst < 1.0), worst


def _run_sync(target, steps=400, ref=None, xp=np):
    return _run(target, A, steps, xp, ref, servo.advance_synchronized)


@pytest.mark.parametrize("target", [np.full(7, 0.3), np.array([0.3, -0.02, 0.5, -1.0, 0.01, 0.2, -0.4]),
                                    np.array([0.02, 0, 0, 0, 0, 0, 0]), np.full(7, 1e-4), np.full(7, 2.0)])
def test_synchronized_profile_keeps_every_joint_limit_and_lands(target):
    pos, vel = _run_sync(target)
    acc = np.diff(vel, axis=0) / DT
    assert np.all(np.abs(vel) <= V + 1e-9)
    assert np.all(np.abs(acc) <= A * (1 + 1e-9))
    np.testing.assert_allclose(pos[-1], target, atol=1e-12)


def test_synchronized_profile_moves_on_the_joint_space_line_and_joints_arrive_together():
    """From rest every joint is the same fraction of the way at every substep (the per-joint
    profile lets the fast joints arrive first: checked to fail)."""
    target = np.array([0.3, -0.02, 0.5, -1.0, 0.01, 0.2, -0.4])
    for run, straight in ((_run_sync(target)[0], True), (_run(target, A)[0], False)):
        frac = run / target                                   # (steps, 7) fraction done per joint
        spread = np.max(frac.max(axis=1) - frac.min(axis=1))
        assert (spread < 1e-9) if straight else (spread > 0.2), spread


def test_synchronized_profile_turns_a_moving_reference_toward_a_new_target():
    """A new target while moving elsewhere (the policy retargets every 50 ms): the velocity
    left over turns within the acceleration limits and the reference lands."""
    pos, vel = _run_sync(np.full(7, 0.5), steps=8)
    moving = servo.ServoReference(pos[-1], vel[-1])
    target = np.array([-0.1, 0.2, 0.0, 0.3, -0.2, 0.1, 0.0])
    pos2, vel2 = _run_sync(target, ref=moving)
    acc = np.diff(np.vstack([vel[-1:], vel2]), axis=0) / DT
    assert np.all(np.abs(acc) <= A * (1 + 1e-9)) and np.all(np.abs(vel2) <= V + 1e-9)
    np.testing.assert_allclose(pos2[-1], target, atol=1e-12)


def test_synchronized_profile_numpy_and_jax_agree():
    target = np.array([0.3, -0.02, 0.5, -1.0, 0.01, 0.2, -0.4])
    np.testing.assert_allclose(_run_sync(target, 60)[0], _run_sync(target, 60, xp=jnp)[0], atol=2e-5)


def test_the_one_arm_synchronized_generator_equals_the_array_one():
    """``advance_synchronized_one`` (plain floats, the C MuJoCo path) against
    ``advance_synchronized`` on numpy: random references, at rest and moving fast, and targets
    from on the reference (within eps) to far away."""
    rng = np.random.default_rng(0)
    for _ in range(2000):
        ref = servo.ServoReference(rng.normal(size=7) * 0.3, rng.normal(size=7) * rng.choice([0.0, 0.01, 0.5, 2.0]))
        target = ref.position + rng.normal(size=7) * rng.choice([0.0, 1e-10, 1e-4, 0.01, 0.3, 2.0])
        a = servo.advance_synchronized(ref, target, DT, V, A, np)
        b = servo.advance_synchronized_one(ref, target, DT, V, A)
        np.testing.assert_allclose(b.position, a.position, rtol=0, atol=1e-15)
        np.testing.assert_allclose(b.velocity, a.velocity, rtol=0, atol=1e-13)


@pytest.mark.parametrize("where", ["target", "velocity"])
def test_the_one_arm_generator_spreads_a_nan_as_the_array_one_does(where):
    ref = servo.ServoReference(np.zeros(7), np.zeros(7))
    target = np.full(7, 0.01)
    (target if where == "target" else ref.velocity)[3] = np.nan
    a = servo.advance_synchronized(ref, target, DT, V, A, np)
    b = servo.advance_synchronized_one(ref, target, DT, V, A)
    assert np.isnan(a.position).all()  # numpy: every joint
    np.testing.assert_array_equal(np.isnan(b.position), np.isnan(a.position))


def test_the_c_mujoco_substep_uses_the_one_arm_generator_on_one_arm_only(monkeypatch):
    """TaskModel.servo_substep: numpy and one arm -> the float version; a batch of arms or JAX ->
    the array version (checked by making the float version fail)."""
    from pushjax.config import EnvConfig, TaskConfig
    from pushjax.task_model import TaskModel

    core = TaskModel(EnvConfig(object_name="block", task=TaskConfig(servo_profile="synchronized")))
    ref = servo.at_rest(np.zeros(7), np)
    target = np.full(7, 0.01)
    want = servo.advance_synchronized(ref, target, core.substep_dt, V, A, np)
    got, ctrl = core.servo_substep(ref, target, np)
    np.testing.assert_allclose(got.position, want.position, atol=1e-15)
    monkeypatch.setattr(servo, "advance_synchronized_one", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        core.servo_substep(ref, target, np)
    batch = servo.at_rest(np.zeros((3, 7)), np)
    assert core.servo_substep(batch, np.full((3, 7), 0.01), np)[0].position.shape == (3, 7)
    assert np.asarray(core.servo_substep(servo.at_rest(jnp.zeros(7), jnp), jnp.full(7, 0.01), jnp)[1]).shape == (7,)
