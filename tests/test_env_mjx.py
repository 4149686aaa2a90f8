"""The MJX environment: per-episode randomization, MJX vs C MuJoCo parity, truncation,
non-finite recovery. Uses the CPU MJX backend (warp where installed)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pushjax.config import EnvConfig, RandomizationConfig, TaskConfig
from pushjax.mujoco_env import MujocoPushEnv
from pushjax.randomization import draw_episode
from pushjax.scripted import scripted_action
from pushjax.wrappers import wrap_for_training


def test_randomized_values_stay_in_table1_ranges():
    r, t = RandomizationConfig(), TaskConfig()
    keys = jax.random.split(jax.random.PRNGKey(0), 2000)
    p = jax.vmap(lambda k: draw_episode(k, r, t, 0.35, 0.75))(keys)
    assert float(p.mass.min()) >= 0.2 and float(p.mass.max()) <= 0.5
    assert float(p.friction.min()) >= 0.5 and float(p.friction.max()) <= 1.0
    assert float(p.object_xy[:, 0].min()) >= 0.45 and float(p.object_xy[:, 0].max()) <= 0.55
    assert float(p.object_xy[:, 1].min()) >= 0.10 and float(p.object_xy[:, 1].max()) <= 0.20
    assert float(jnp.abs(p.object_yaw).max()) <= 0.15
    assert float(p.mass.std()) > 0.05  # actually spread over the range


@pytest.fixture(scope="module")
def wrapped(mjx_env):
    env = wrap_for_training(mjx_env, episode_length=3)
    return env, jax.jit(env.reset), jax.jit(env.step)


def test_each_episode_draws_new_parameters(wrapped):
    env, reset, step = wrapped
    s = reset(jax.random.split(jax.random.PRNGKey(1), 2))
    masses, xys, truncs = [np.asarray(s.info["mass"])], [np.asarray(s.obs[:, 3:5])], []
    for _ in range(3 * 3):  # three episodes of 3 steps
        s = step(s, jnp.zeros((2, 3)))
        truncs.append(np.asarray(s.info["truncation"]))
        if float(s.done[0]):
            masses.append(np.asarray(s.info["mass"]))
            xys.append(np.asarray(s.obs[:, 3:5]))
    masses = np.array(masses)
    assert len(masses) >= 3
    assert len(np.unique(np.round(masses[:, 0], 6))) == len(masses)  # new draw every episode
    assert np.array(truncs).sum() >= 2  # truncation is flagged for the learner


def test_nonfinite_state_is_reset_and_counted(wrapped):
    env, reset, step = wrapped
    s = reset(jax.random.split(jax.random.PRNGKey(2), 2))
    d = s.pipeline_state
    s = s.replace(pipeline_state=d.replace(qvel=d.qvel.at[0].set(jnp.nan)))
    s = step(s, jnp.zeros((2, 3)))
    assert float(s.metrics["nonfinite"][0]) == 1.0 and float(s.done[0]) == 1.0
    assert float(s.reward[0]) == 0.0
    assert np.all(np.isfinite(np.asarray(s.obs))) and np.all(np.isfinite(np.asarray(s.pipeline_state.qpos)))
    s = step(s, jnp.zeros((2, 3)))
    assert np.all(np.isfinite(np.asarray(s.obs)))


def test_mjx_and_c_mujoco_agree_over_a_short_horizon(mjx_env):
    cfg = mjx_env.cfg
    c = MujocoPushEnv(cfg, core=mjx_env.core)
    key = jax.random.PRNGKey(3)
    reset, step = jax.jit(mjx_env.reset), jax.jit(mjx_env.step)
    s = reset(key)
    obs_c = c.reset(jax.random.split(key)[1])
    target = np.asarray(cfg.task.target_xy_m)
    np.testing.assert_allclose(np.asarray(s.obs), obs_c, atol=1e-4)
    # the object's yaw (observe_object_yaw) at reset: the drawn yaw, on both backends
    yaw_of_state = jax.jit(lambda d: mjx_env._view(d, jnp.asarray(target)).object_yaw)
    drawn = float(c.params.object_yaw)
    assert abs(drawn) > 1e-3
    assert float(yaw_of_state(s.pipeline_state)) == pytest.approx(drawn, abs=1e-5)
    assert float(c.view().object_yaw) == pytest.approx(drawn, abs=1e-6)  # the draw is float32
    for _ in range(10):
        a = scripted_action(obs_c, target, cfg.task, np)
        s = step(s, jnp.asarray(a, jnp.float32))
        obs_c, _, info = c.step(a)
    assert info.contact  # the last steps push the object
    # After 0.5 s, the last two of them pushing: the pusher (m) and yaw agree to well under a
    # millimetre, the pushed object to a few mm. Pushing is chaotic: float32 MJX and float64
    # C MuJoCo drift apart by ~15-30 % of the distance pushed (NOTES.md, fifth session), so a
    # longer horizon compares statistics (tests/test_eval.py), not trajectories.
    obs_m = np.asarray(s.obs)
    np.testing.assert_allclose(obs_m[5:7], obs_c[5:7], atol=1e-3)
    np.testing.assert_allclose(obs_m[2], obs_c[2], atol=1e-3)
    np.testing.assert_allclose(obs_m[3:5], obs_c[3:5], atol=6e-3)
    # ... and after the push, which turned the object (float32 vs float64 pushing drift as above)
    assert float(yaw_of_state(s.pipeline_state)) == pytest.approx(float(c.view().object_yaw), abs=2e-2)


def test_shaping_term_is_logged_in_a_wrapped_rollout():
    """Every reward term must be in the reset's metrics too (Brax scans need one structure)."""
    import dataclasses

    from pushjax.config import EnvConfig, TaskConfig
    from pushjax.mjx_env import PushEnv
    from pushjax.wrappers import wrap_for_training

    cfg = EnvConfig(task=dataclasses.replace(TaskConfig(), progress_shaping_per_m=30.0, max_steps=3))
    env = wrap_for_training(PushEnv(cfg, max_worlds=2), episode_length=3)
    s = jax.jit(env.reset)(jax.random.split(jax.random.PRNGKey(0), 2))
    step = jax.jit(env.step)
    for _ in range(2):
        s = step(s, jnp.tile(jnp.array([0.0, -1.0, 0.0]), (2, 1)))
    assert "reward/shaping" in s.metrics and np.all(np.isfinite(s.metrics["reward/shaping"]))


def test_a_scripted_push_reads_as_contact_on_c_mujoco():
    """The reward's contact is read over the whole control step: while the scripted pusher moves
    the object, (nearly) every step counts as in contact (a last-substep reading flickered)."""
    from pushjax.policy import load_policy

    env, pol = MujocoPushEnv(EnvConfig()), load_policy("scripted")
    obs = env.reset(jax.random.PRNGKey(0))
    pushing = touching = 0
    for _ in range(100):
        d2_before = obs[1]
        obs, done, info = env.step(np.asarray(pol.act(obs, env.params.target_xy)))
        if d2_before - obs[1] > 0.005:  # the object moved >= 5 mm toward the target this step
            pushing += 1
            touching += info.contact
        if done:
            break
    # Over the whole step, (nearly) every pushing step reads contact; a last-substep reading gave
    # about half. Not all: after a hard hit the object may coast a step or two ahead of the pusher
    # (seen on C MuJoCo 4.1, whose push diverges chaotically from 4.0's after 12 identical steps).
    assert pushing >= 10 and touching >= 0.8 * pushing


def test_warp_solver_iteration_warnings_are_off_buffer_warnings_on(mjx_env):
    """MJX-Warp's per-call "iterations limit reached" prints are silenced; contact and
    constraint-buffer overflow warnings stay on."""
    if mjx_env.impl != "warp":
        pytest.skip("MJX-Warp only")
    import mujoco.mjx.third_party.mujoco_warp as mjw

    flags = int(mjx_env.mx.opt._impl.warn_overflow)
    assert not flags & int(mjw.OverflowType.ITERATIONS)
    assert not flags & int(mjw.OverflowType.LS_ITERATIONS)
    assert flags & int(mjw.OverflowType.NEFC) and flags & int(mjw.OverflowType.NARROWPHASE)


def _lay_on_side(qpos, adr: int, xp):
    """The object's free joint turned 90 deg about x: a side face toward the table."""
    quat = [0.70710678, 0.70710678, 0.0, 0.0]
    if xp is np:
        qpos[adr + 3:adr + 7] = quat
        return qpos
    return qpos.at[adr + 3:adr + 7].set(jnp.array(quat))


def test_an_object_on_its_side_reads_as_toppled_on_both_backends(mjx_env):
    """pushjax.task.toppled: upright after reset, toppled once the object lies on a side face,
    on MJX (metrics['toppled']) and C MuJoCo (StepInfo.toppled) alike."""
    import mujoco

    c = MujocoPushEnv(mjx_env.cfg, core=mjx_env.core)
    key = jax.random.PRNGKey(5)
    c.reset(key)
    adr = c.core.ids.object_qpos_adr
    _, _, info = c.step(np.zeros(3))
    assert not info.toppled and float(c.view().object_tilt) < 0.1
    _lay_on_side(c.data.qpos, adr, np)
    mujoco.mj_forward(c.model, c.data)
    assert float(c.view().object_tilt) == pytest.approx(np.pi / 2, abs=1e-6)
    _, _, info = c.step(np.zeros(3))
    assert info.toppled

    s = jax.jit(mjx_env.reset)(key)
    step = jax.jit(mjx_env.step)
    assert float(step(s, jnp.zeros(3)).metrics["toppled"]) == 0.0
    d = s.pipeline_state
    s = s.replace(pipeline_state=d.replace(qpos=_lay_on_side(d.qpos, int(mjx_env.core.ids.object_qpos_adr), jnp)))
    assert float(step(s, jnp.zeros(3)).metrics["toppled"]) == 1.0
