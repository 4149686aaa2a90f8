"""Scene composition: every object loads in C MuJoCo and MJX; bad object files fail clearly."""
import mujoco
import pytest
from mujoco import mjx

from pushjax.config import BUILTIN_OBJECTS, MJCF_DIR
from pushjax.scene import ObjectFileError, build_scene


def test_scene_xml_loads_in_plain_mujoco():
    m = mujoco.MjModel.from_xml_path(str(MJCF_DIR / "scene.xml"))
    names = [m.joint(i).name for i in range(m.njnt)]
    assert [f"joint{i}" for i in range(1, 8)] == names[:7]
    assert m.site("pusher").id >= 0 and m.body("object").id >= 0 and m.body("target").id >= 0


@pytest.mark.parametrize("name", BUILTIN_OBJECTS)
def test_object_loads_in_mujoco_and_mjx(name):
    scene = build_scene(name)
    m = scene.model
    assert m.body("object").id == scene.ids.object_body
    assert len(scene.ids.contact_sensor_adr) == len(scene.ids.object_geoms) >= 1
    mjx.put_model(m, impl="jax")  # raises for geom pairs the JAX backend cannot collide


def test_only_pusher_and_object_collide():
    m = build_scene("block").model
    colliding = [m.geom(i).name for i in range(m.ngeom) if m.geom_contype[i] or m.geom_conaffinity[i]]
    assert sorted(colliding) == ["object/block", "pusher_fingers", "table"]


def _write(tmp_path, body):
    p = tmp_path / "obj.xml"
    p.write_text(f"<mujoco><worldbody>{body}</worldbody></mujoco>")
    return str(p)


def test_missing_object_body_is_a_clear_error(tmp_path):
    path = _write(tmp_path, '<body name="thing"><geom type="box" size=".02 .02 .02"/></body>')
    with pytest.raises(ObjectFileError, match="no body named 'object'"):
        build_scene(path)


def test_cylinder_geom_is_rejected_with_a_hint(tmp_path):
    path = _write(tmp_path, '<body name="object"><geom name="c" type="cylinder" size=".03 .02"/></body>')
    with pytest.raises(ObjectFileError, match="convex mesh prism"):
        build_scene(path)


def test_unreadable_or_missing_path(tmp_path):
    with pytest.raises(ObjectFileError, match="does not exist"):
        build_scene(str(tmp_path / "nope.xml"))
    with pytest.raises(ObjectFileError, match="unknown object"):
        build_scene("dodecahedron")


def test_invalid_xml_is_a_clear_error(tmp_path):
    p = tmp_path / "bad.xml"
    p.write_text("<mujoco><worldbody><body name='object'>")
    with pytest.raises(ObjectFileError, match="not valid MJCF"):
        build_scene(str(p))


def test_user_object_file_is_accepted(tmp_path):
    path = _write(tmp_path, '<body name="object"><geom name="b" type="box" size=".03 .02 .02" mass=".3"/></body>')
    scene = build_scene(path)
    assert scene.object_name == "obj" and scene.model.body("object").jntnum == 1


def test_ready_pose_is_the_panda_keyframe_and_inside_the_joint_limits():
    """READY_Q is read from mjcf/panda.xml's 'ready' keyframe (Franka's examples' pose)."""
    import math

    from pushjax import franka
    m = mujoco.MjModel.from_xml_path(str(MJCF_DIR / "panda.xml"))
    assert franka.READY_Q == tuple(m.key("ready").qpos[:7])
    assert franka.READY_Q == pytest.approx((0, -math.pi / 4, 0, -3 * math.pi / 4, 0, math.pi / 2, math.pi / 4))
    assert all(lo < q < hi for q, lo, hi in zip(franka.READY_Q, franka.FRANKA_Q_LOWER, franka.FRANKA_Q_UPPER))


def test_a_file_that_is_not_xml_is_named_so(tmp_path):
    f = tmp_path / "object.txt"
    f.write_text("<mujoco/>")
    with pytest.raises(ObjectFileError, match=r"is not an \.xml file \(MJCF\); name it NAME\.xml"):
        build_scene(str(f))


def test_an_mjcf_parse_error_keeps_the_parsers_detail(tmp_path):
    f = tmp_path / "bad.xml"
    f.write_text('<mujoco><worldbody><body name="object"><geom type="box" size="1 1"\n</worldbody></mujoco>')
    with pytest.raises(ObjectFileError, match="not valid MJCF: XML parse error .*Line number"):
        build_scene(str(f))
