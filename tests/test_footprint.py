"""The shape descriptor (pushjax.footprint; TaskConfig.observe_object_shape): the footprint's
support about the CoM, checked against hand-computed cases, rotation, a CoM offset, meshes,
compounds, family slots and the observation on both simulators."""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pushjax import footprint, shapes, task
from pushjax.config import OBJECTS_DIR, ConfigError, EnvConfig, TaskConfig
from pushjax.contact import no_contact
from pushjax.scene import build_scene

EVAL_SET = OBJECTS_DIR / "eval_set"


def _object_file(tmp_path, geoms: str, inertial: str = "") -> str:
    path = tmp_path / "obj.xml"
    path.write_text(f'<mujoco><worldbody><body name="object" pos="0.5 0.15 0.02"><freejoint/>{inertial}'
                    f'{geoms}</body></worldbody></mujoco>')
    return str(path)


def test_block_support_is_its_half_extents_and_swaps_at_a_quarter_turn():
    fp = build_scene("block").ids.footprint_xy  # 8 x 5 cm
    h = footprint.support(fp, 0.0, 4, np)       # +x, +y, -x, -y
    np.testing.assert_allclose(h, [0.04, 0.025, 0.04, 0.025], atol=1e-9)
    np.testing.assert_allclose(footprint.support(fp, np.pi / 2, 4, np), [0.025, 0.04, 0.025, 0.04], atol=1e-9)
    # the diagonal: the corner (0.04, 0.025) projected on (1, 1) / sqrt 2
    assert footprint.support(fp, 0.0, 8, np)[1] == pytest.approx((0.04 + 0.025) / np.sqrt(2), abs=1e-9)


def test_turning_the_object_by_one_direction_step_rolls_the_descriptor():
    fp = build_scene(str(EVAL_SET / "eval08_L.xml")).ids.footprint_xy
    k, yaw = 8, 0.3
    h = footprint.support(fp, yaw, k, np)
    np.testing.assert_allclose(footprint.support(fp, yaw + 2 * np.pi / k, k, np), np.roll(h, 1), atol=1e-9)
    assert np.ptp(h) > 0.01  # an L is far from round


def test_an_offset_centre_of_mass_shortens_one_side_and_lengthens_the_other(tmp_path):
    box = '<geom type="box" size="0.03 0.02 0.02"/>'
    offset = _object_file(tmp_path, box, '<inertial pos="0.01 -0.005 0" mass="0.3" diaginertia="1e-4 1e-4 1e-4"/>')
    h = footprint.support(build_scene(offset).ids.footprint_xy, 0.0, 4, np)
    np.testing.assert_allclose(h, [0.03 - 0.01, 0.02 + 0.005, 0.03 + 0.01, 0.02 - 0.005], atol=1e-9)


def test_a_rotated_and_shifted_geom_is_placed_in_the_body_frame(tmp_path):
    geom = '<geom type="box" size="0.03 0.01 0.02" pos="0.01 0 0" euler="0 0 90"/>'
    h = footprint.support(build_scene(_object_file(tmp_path, geom)).ids.footprint_xy, 0.0, 4, np)
    # CoM at the geom's centre (the only geom): the box's long side now along y
    np.testing.assert_allclose(h, [0.01, 0.03, 0.01, 0.03], atol=1e-6)


def test_a_round_mesh_prism_reaches_its_radius_every_way():
    h = footprint.support(build_scene("circle").ids.footprint_xy, 0.7, 16, np)
    assert np.ptp(h) < 1e-3 and 0.02 < h.mean() < 0.05


def test_an_L_compound_has_the_support_of_its_bounding_square_about_the_com():
    import json
    params = json.loads((EVAL_SET / "shapes.json").read_text())["eval03_L"]
    a, off = params["arm_m"], np.asarray(params["com_offset_m"])
    h = footprint.support(build_scene(str(EVAL_SET / "eval03_L.xml")).ids.footprint_xy, 0.0, 4, np)
    # both arms lie in the square [-a/2, a/2]^2 and reach its four sides; the CoM sits at the
    # offset (the file rounds to 10 um)
    np.testing.assert_allclose(h, [a / 2 - off[0], a / 2 - off[1], a / 2 + off[0], a / 2 + off[1]], atol=2e-5)


def test_family_slots_see_their_own_footprint(tmp_path, monkeypatch):
    monkeypatch.setenv("PUSHJAX_SHAPES_DIR", str(tmp_path))
    from pushjax.task_model import TaskModel
    core = TaskModel(EnvConfig(object_family="train", family_count=5))
    paths = shapes.family_files("train", 5, 0)
    for slot, path in enumerate(paths):
        alone = footprint.support(build_scene(str(path)).ids.footprint_xy, 0.4, 8, np)
        padded = footprint.support(np.asarray(core.ids_for(jnp.asarray(slot)).footprint_xy), 0.4, 8, np)
        np.testing.assert_allclose(padded, alone, atol=1e-6)


def test_the_observation_ends_with_the_descriptor_on_both_simulators():
    from pushjax.mjx_env import PushEnv
    from pushjax.mujoco_env import MujocoPushEnv

    t = TaskConfig(observe_object_shape=8, observe_object_yaw=True)
    cfg = EnvConfig(object_name="triangle", impl="jax", task=t)
    env = PushEnv(cfg, max_worlds=1)
    key = jax.random.PRNGKey(5)
    obs_m = np.asarray(jax.jit(env.reset)(key).obs)
    c = MujocoPushEnv(cfg, core=env.core)
    obs_c = c.reset(jax.random.split(key)[1])
    assert obs_m.shape == obs_c.shape == (t.observation_size,) == (17,)
    expected = footprint.support(c.core.ids.footprint_xy, float(c.params.object_yaw), 8, np)
    np.testing.assert_allclose(obs_c[-8:], expected, atol=1e-6)
    np.testing.assert_allclose(obs_m[-8:], expected, atol=1e-5)
    assert task.observation_names(t)[-8:] == tuple(f"shape_{k}" for k in range(8))


def test_a_view_without_the_descriptor_is_refused_when_the_task_observes_it():
    z2 = np.zeros(2)
    v = task.TaskView(z2, 0.0, z2, z2, no_contact(np))
    with pytest.raises(ValueError, match="observes the object's shape"):
        task.observe(v, TaskConfig(observe_object_shape=4), np)


@pytest.mark.parametrize("k", [-1, 65])
def test_a_bad_direction_count_is_a_config_error(k):
    with pytest.raises(ConfigError, match="observe_object_shape"):
        dataclasses.replace(TaskConfig(), observe_object_shape=k).validate()


def test_geoms_that_collide_with_nothing_are_not_in_the_footprint():
    from pushjax.real.sim_scene import build_tagged_scene
    tagged = build_tagged_scene("triangle").scene  # the deploy scene: AprilTags on the object body
    ids = tagged.ids
    tags = [g for g in np.nonzero(tagged.model.geom_bodyid == ids.object_body)[0]
            if tagged.model.geom_contype[g] == 0 and tagged.model.geom_conaffinity[g] == 0]
    assert tags  # the scene does hold visual-only geoms on the object
    np.testing.assert_allclose(footprint.support(ids.footprint_xy, 0.3, 8, np),
                               footprint.support(build_scene("triangle").ids.footprint_xy, 0.3, 8, np), atol=1e-9)


def test_the_robot_needs_the_object_file_for_a_shape_policy(tmp_path):
    from pushjax.real import cli
    with pytest.raises(cli.CliError, match="--object FILE"):
        cli._object_footprint(None, TaskConfig(observe_object_shape=8))
    assert cli._object_footprint(None, TaskConfig()) is None  # other policies need no object file
    np.testing.assert_array_equal(cli._object_footprint("hexagon", TaskConfig(observe_object_shape=8)),
                                  build_scene("hexagon").ids.footprint_xy)


def test_a_geom_other_than_box_or_mesh_is_refused():
    import mujoco
    m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body name="object"><freejoint/>'
                                       '<geom type="sphere" size="0.02"/></body></worldbody></mujoco>')
    with pytest.raises(ValueError, match="box and mesh"):
        footprint.footprint_xy(m, 1)
