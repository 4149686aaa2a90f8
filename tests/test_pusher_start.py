"""Pusher starts anywhere in the workspace (RandomizationConfig.pusher_start_anywhere_fraction):
the draw keeps clear of the object, stays in the workspace, leaves every other episode value
alone, and a start from it is a real, contact-free arm pose on C MuJoCo and on a family scene."""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pushjax import randomization
from pushjax.config import ConfigError, EnvConfig, RandomizationConfig, TaskConfig, TrainConfig
from pushjax.task_model import TaskModel

TASK = TaskConfig()
HOME = jnp.asarray(TASK.pusher_start_xy_m, jnp.float32)
OBJ = jnp.array([0.5, 0.15])


def _draws(fraction, radius=0.05, n=2000):
    rand = RandomizationConfig(pusher_start_anywhere_fraction=fraction)
    keys = jax.random.split(jax.random.PRNGKey(0), n)
    return np.asarray(jax.vmap(lambda k: randomization.pusher_start(k, rand, TASK, OBJ, radius, HOME))(keys))


def test_every_anywhere_start_is_clear_of_the_object_and_inside_the_workspace():
    xy = _draws(1.0, radius=0.05)
    assert np.linalg.norm(xy - np.asarray(OBJ), axis=1).min() >= 0.05 + RandomizationConfig().pusher_start_clearance_m
    assert TASK.ee_x_range_m[0] <= xy[:, 0].min() and xy[:, 0].max() <= TASK.ee_x_range_m[1]
    assert TASK.ee_y_range_m[0] <= xy[:, 1].min() and xy[:, 1].max() <= TASK.ee_y_range_m[1]
    # spread over the workspace, past the object too (y below it) and at the far edges
    assert xy[:, 1].min() < -0.25 and xy[:, 1].max() > 0.35 and xy[:, 0].min() < 0.32 and xy[:, 0].max() > 0.68


def test_the_fraction_sets_how_many_starts_move():
    assert np.all(_draws(0.0) == np.asarray(HOME))
    moved = np.any(_draws(0.3) != np.asarray(HOME), axis=1).mean()
    assert 0.26 < moved < 0.34


def test_an_object_that_covers_the_workspace_leaves_the_home_start():
    assert np.all(_draws(1.0, radius=2.0, n=50) == np.asarray(HOME))


def test_only_the_pusher_start_changes_and_off_means_the_same_episodes():
    base = TaskModel(EnvConfig(object_name="triangle"))
    keys = jax.random.split(jax.random.PRNGKey(3), 64)
    p0 = jax.vmap(base.episode)(keys)
    off = TaskModel(dataclasses.replace(base.cfg, randomization=RandomizationConfig(pusher_start_anywhere_fraction=0.0)))
    assert all(np.array_equal(a, b) for a, b in zip(p0, jax.vmap(off.episode)(keys)))
    on = TaskModel(dataclasses.replace(base.cfg, randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    p1 = jax.vmap(on.episode)(keys)
    for name in p0._fields:
        same = np.array_equal(getattr(p0, name), getattr(p1, name))
        assert same == (name != "pusher_xy"), name


def test_a_start_from_anywhere_is_a_contact_free_arm_pose_on_c_mujoco():
    from pushjax.mujoco_env import MujocoPushEnv
    env = MujocoPushEnv(EnvConfig(object_name="block",
                                  randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    for i in range(6):
        env.reset(jax.random.PRNGKey(i))
        v = env.view()
        drawn = np.asarray(env.params.pusher_xy)
        assert np.linalg.norm(drawn - np.asarray(TASK.pusher_start_xy_m)) > 0.03   # it moved
        assert np.linalg.norm(np.asarray(v.pusher_xy) - drawn) < 0.005            # the arm is there (IK)
        assert float(v.contact.normal_force) == 0.0                                  # no contact


def test_a_family_start_keeps_clear_of_the_episodes_own_shape(tmp_path, monkeypatch):
    monkeypatch.setenv("PUSHJAX_SHAPES_DIR", str(tmp_path))
    core = TaskModel(EnvConfig(object_family="train", family_count=3, impl="warp",
                               randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    radii = np.linalg.norm(np.asarray(core.ids.slot_footprint_xy), axis=-1).max(axis=1)
    assert radii.max() - radii.min() > 0.005  # the shapes differ, so the per-slot radius matters
    p = jax.vmap(core.episode)(jax.random.split(jax.random.PRNGKey(1), 3000))
    clearance = RandomizationConfig().pusher_start_clearance_m
    dist = np.linalg.norm(np.asarray(p.pusher_xy) - np.asarray(p.object_xy), axis=1)
    assert (dist - radii[np.asarray(p.slot)]).min() >= clearance - 1e-6
    # the largest shape's circle does not stand in for every shape: some starts come closer
    assert (dist < radii.max() + clearance).any()


@pytest.mark.parametrize("fraction", [-0.1, 1.5, float("nan")])
def test_a_bad_fraction_is_a_config_error(fraction):
    rand = RandomizationConfig(pusher_start_anywhere_fraction=fraction)
    with pytest.raises(ConfigError, match="--pusher-start-anywhere takes the fraction"):
        TrainConfig(env=EnvConfig(randomization=rand)).validate()
