"""Pusher starts anywhere in the workspace (RandomizationConfig.pusher_start_anywhere_fraction):
the draw keeps clear of the object, stays in the workspace, leaves every other episode value
alone, and a start from it is a real, contact-free arm pose on C MuJoCo and on a family scene."""
import dataclasses
import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pushjax import randomization
from pushjax.config import ConfigError, EnvConfig, RandomizationConfig, TaskConfig, TrainConfig
from pushjax.task_model import TaskModel

REPO = pathlib.Path(__file__).resolve().parent.parent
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


def test_off_draws_the_episodes_as_before_and_on_changes_only_the_pusher_start():
    base = TaskModel(EnvConfig(object_name="triangle"))
    keys = jax.random.split(jax.random.PRNGKey(3), 64)
    before = jax.vmap(lambda k: randomization.draw_episode(k, base.cfg.randomization, base.task_cfg,
                                                           base.ids.nominal_mass, base.nominal_friction))(keys)
    p0 = jax.vmap(base.episode)(keys)
    assert all(np.array_equal(a, b) for a, b in zip(before, p0))
    on = TaskModel(dataclasses.replace(base.cfg, randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    p1 = jax.vmap(on.episode)(keys)
    for name in p0._fields:
        same = np.array_equal(getattr(p0, name), getattr(p1, name))
        assert same == (name != "pusher_xy"), name


EVAL_BOX = str(REPO / "mjcf/objects/eval_set/eval00_box.xml")  # its CoM 1.7 cm off the body origin


def test_every_start_keeps_clear_of_the_objects_real_corners():
    """The object's geoms placed by MuJoCo's kinematics: the pusher's centre starts at least the
    clearance from every corner (the footprint is about the CoM, the pose about the body origin)."""
    core = TaskModel(EnvConfig(object_name="eval00_box", object_xml=EVAL_BOX,
                               randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    p = jax.tree.map(np.asarray, jax.vmap(core.episode)(jax.random.split(jax.random.PRNGKey(5), 3000)))
    gaps = _corner_gaps(core.scene.model, core.ids.object_body, core.ids.object_qpos_adr, p)
    clearance = RandomizationConfig().pusher_start_clearance_m
    assert gaps.min() >= clearance - 1e-5
    assert gaps.min() < clearance + 0.005  # the draws do come close: the bound is tested, not avoided


def test_a_start_from_anywhere_is_a_contact_free_arm_pose_on_c_mujoco():
    from pushjax.mujoco_env import MujocoPushEnv
    env = MujocoPushEnv(EnvConfig(object_name="block",
                                  randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    moved = 0
    for i in range(6):
        env.reset(jax.random.PRNGKey(i))
        v = env.view()
        assert np.linalg.norm(np.asarray(v.pusher_xy) - np.asarray(env.params.pusher_xy)) < 0.002  # the arm is there
        assert float(v.contact.normal_force) == 0.0                                              # no contact
        moved += np.linalg.norm(np.asarray(v.pusher_xy) - np.asarray(TASK.pusher_start_xy_m)) > 0.05
    assert moved >= 3


def test_the_start_ik_reaches_the_corners_of_the_workspace():
    """(0.30, -0.30) needs more than 8 iterations from home; (0.70, 0.40) lies just past the arm's
    reach (6.7 mm short even with 100 iterations; inside the clearance's 12.5 mm spare margin)."""
    core = TaskModel(EnvConfig(randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    t = core.task_cfg
    corners = jnp.array([[x, y] for x in t.ee_x_range_m for y in t.ee_y_range_m], jnp.float32)
    reached = jax.vmap(lambda q: core.kin.fk(q)[0][:2])(jax.vmap(core.start_q)(corners))
    miss = np.linalg.norm(np.asarray(reached) - np.asarray(corners), axis=1)
    far = np.isclose(np.asarray(corners), [t.ee_x_range_m[1], t.ee_y_range_m[1]]).all(axis=1)
    assert miss[~far].max() < 0.001 and miss[far].max() < 0.008


def test_evaluation_objects_share_the_compiled_draw_only_from_the_home_start():
    from pushjax.evaluation.runner import MujocoRunner
    objs = [str(REPO / f"mjcf/objects/eval_set/{n}.xml") for n in ("eval00_box", "eval03_L")]  # same mass, friction
    for fraction, shared in ((0.0, True), (1.0, False)):
        runner = MujocoRunner()
        rand = RandomizationConfig(pusher_start_anywhere_fraction=fraction)
        a, b = (runner.make_env(EnvConfig(object_name=pathlib.Path(o).stem, object_xml=o, randomization=rand))
                for o in objs)
        assert (a._episode is b._episode) == shared, fraction


def _corner_gaps(model, body, qpos_adr, params):
    """Per episode: the distance, m, from the pusher's start to the nearest corner of ``body``'s
    geoms (per episode: an int or an array of bodies / qpos addresses), placed by MuJoCo."""
    import mujoco

    from pushjax import footprint
    d = mujoco.MjData(model)
    n = len(params.pusher_xy)
    bodies, adrs = np.broadcast_to(body, n), np.broadcast_to(qpos_adr, n)
    gaps = []
    for b, a, xy, yaw, start in zip(bodies, adrs, params.object_xy, params.object_yaw, params.pusher_xy):
        d.qpos[a:a + 7] = [*xy, 0.05, np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        mujoco.mj_kinematics(model, d)
        corners = np.concatenate([d.geom_xpos[g] + footprint.geom_points(model, g) @ d.geom_xmat[g].reshape(3, 3).T
                                  for g in footprint.colliding_geoms(model, int(b))])
        gaps.append(np.linalg.norm(corners[:, :2] - start, axis=1).min())
    return np.array(gaps)


def test_a_family_start_keeps_clear_of_the_episodes_own_shape(tmp_path, monkeypatch):
    """train-broad's first three shapes: one whose corners reach farther from the body origin
    than from the CoM (a radius about the CoM would be too small for it), and radii that differ
    by > 5 mm (the largest shape's circle would be too large for the others)."""
    monkeypatch.setenv("PUSHJAX_SHAPES_DIR", str(tmp_path))
    core = TaskModel(EnvConfig(object_family="train-broad", family_count=3, impl="warp",
                               randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    ids = core.ids
    p = jax.tree.map(np.asarray, jax.vmap(core.episode)(jax.random.split(jax.random.PRNGKey(1), 3000)))
    gaps = _corner_gaps(core.scene.model, ids.slot_bodies[p.slot], ids.slot_qpos_adr[p.slot], p)
    clearance = RandomizationConfig().pusher_start_clearance_m
    assert gaps.min() >= clearance - 1e-5
    for k in range(core.slots):  # every shape's draws come close to its own circle: none kept farther off
        assert gaps[p.slot == k].min() < clearance + 0.005, k


@pytest.mark.parametrize("fraction", [-0.1, 1.5, float("nan")])
def test_a_bad_fraction_is_a_config_error(fraction):
    rand = RandomizationConfig(pusher_start_anywhere_fraction=fraction)
    with pytest.raises(ConfigError, match="--pusher-start-anywhere takes the fraction"):
        TrainConfig(env=EnvConfig(randomization=rand)).validate()
