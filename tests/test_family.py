"""Training on a family of shapes: one MJX scene holding several objects, one active per
episode at the start pose, the others parked out of reach, floating (gravity compensated)."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pushjax.config import ConfigError, EnvConfig, TrainConfig
from pushjax.task_model import PARK_LIFT_M, PARK_X_M, TaskModel

FAMILY = EnvConfig(object_family="train", family_count=3, impl="warp")


@pytest.fixture(scope="module")
def family_env(tmp_path_factory):
    import os
    os.environ["PUSHJAX_SHAPES_DIR"] = str(tmp_path_factory.mktemp("shapes"))
    from pushjax.mjx_env import PushEnv
    from pushjax.wrappers import wrap_for_training
    env = PushEnv(FAMILY, max_worlds=8)
    w = wrap_for_training(env, 20)
    return env, jax.jit(w.reset), jax.jit(w.step)


def test_each_episode_pushes_one_object_and_parks_the_others(family_env):
    env, reset, step = family_env
    assert env.core.slots == 3
    s = reset(jax.random.split(jax.random.PRNGKey(0), 8))
    slots = np.asarray(s.info["slot"])
    assert len(set(slots.tolist())) > 1  # the object differs between episodes
    bodies = env.core.ids.slot_bodies
    pos = np.asarray(s.pipeline_state.xipos)[:, bodies, :]
    for e, k in enumerate(slots):
        assert np.all(pos[e, k, :2] < [0.6, 0.25]) and pos[e, k, 0] > 0.4   # the active one at the start
        parked = [j for j in range(3) if j != k]
        assert np.all(pos[e, parked, 0] > PARK_X_M - 0.05)                    # the others out of reach
    obs = np.asarray(s.obs)
    np.testing.assert_allclose(obs[:, 3:5], pos[np.arange(8), slots, :2], atol=1e-5)  # px, py: the active one
    for _ in range(12):
        s = step(s, jnp.tile(jnp.array([0.0, -1.0, 0.0]), (8, 1)))
    assert np.all(np.isfinite(np.asarray(s.obs))) and float(np.max(np.asarray(s.metrics["nonfinite"]))) == 0
    still = np.asarray(s.pipeline_state.xipos)[:, bodies, :]
    for e, k in enumerate(np.asarray(s.info["slot"])):
        parked = [j for j in range(3) if j != k]
        assert np.all(still[e, parked, 0] > PARK_X_M - 0.05)


def test_parked_objects_float_still_and_only_the_active_one_feels_gravity(family_env):
    """Parked objects are gravity compensated (no contacts: they cost the physics nothing); the
    episode's active object is not: lifted 3 cm, it falls back onto the table."""
    env, reset, step = family_env
    s = reset(jax.random.split(jax.random.PRNGKey(1), 8))
    slots, adr = np.asarray(s.info["slot"]), env.core.ids.slot_qpos_adr
    q = np.asarray(s.pipeline_state.qpos).copy()
    for e, k in enumerate(slots):
        q[e, int(adr[k]) + 2] += 0.03
    s = s.replace(pipeline_state=s.pipeline_state.replace(qpos=jnp.asarray(q)))
    for _ in range(10):  # 0.5 s, the arm holding still: no episode ends
        s = step(s, jnp.zeros((8, 3)))
    assert np.array_equal(np.asarray(s.info["slot"]), slots)
    z = np.asarray(s.pipeline_state.xipos)[:, env.core.ids.slot_bodies, 2]
    rest = env.core.rest_height
    for e, k in enumerate(slots):
        assert z[e, k] == pytest.approx(rest, abs=2e-3)                          # fell back onto the table
        parked = [j for j in range(3) if j != k]
        np.testing.assert_allclose(z[e, parked], rest + PARK_LIFT_M, atol=1e-5)  # still floating


def test_the_c_mujoco_env_refuses_a_family_scene():
    from pushjax.mujoco_env import MujocoPushEnv
    core = TaskModel(FAMILY)
    with pytest.raises(ConfigError, match="trains on MJX only"):
        MujocoPushEnv(FAMILY, core=core)


def test_an_unknown_family_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown --object-family 'blobs'"):
        TrainConfig(env=EnvConfig(object_family="blobs")).validate()
