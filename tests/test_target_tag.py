"""The target read from an AprilTag lying on the table (deploy ``--target-tag``): located from the
rendered camera image within a few millimetres, refused clearly when unseen or misused."""
import dataclasses
import json
import pathlib

import mujoco
import numpy as np
import pytest

from pushjax.config import TaskConfig
from pushjax.real import cli as deploy_cli
from pushjax.real import sim_scene
from pushjax.real.perception import PerceptionError
from pushjax.real.pose_source import SimCamera, locate_target_tag
from pushjax.real.tags import TARGET_TAG_ID, TARGET_TAG_SIZE_M

FIXED_TARGET_POLICY = str(pathlib.Path(__file__).resolve().parent.parent / "checkpoints" / "contact")


def _can_render():
    try:
        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1 1 .1' type='plane'/></worldbody></mujoco>")
        mujoco.Renderer(m, 32, 32).close()
        return True
    except Exception:
        return False


needs_render = pytest.mark.skipif(not _can_render(), reason="offscreen rendering unavailable: "
                                  "apt-get install libosmesa6 and set MUJOCO_GL=osmesa")


@pytest.fixture(scope="module")
def scene():
    tagged = sim_scene.build_tagged_scene("block", target_tag_id=TARGET_TAG_ID)
    m = tagged.scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    cam = SimCamera(m, d, tagged.camera, tagged.intrinsics, lambda: 0.0)
    yield tagged, m, d, cam
    cam.close()


@needs_render
@pytest.mark.parametrize("xy", [(0.50, -0.10), (0.45, -0.05), (0.55, -0.12), (0.60, 0.00)])
def test_the_tag_on_the_table_gives_the_target_within_a_millimetre(scene, xy):
    tagged, m, d, cam = scene
    sim_scene.place_target_tag(m, d, xy)
    got = locate_target_tag(cam, sim_scene.true_T_base_cam(m, d), TARGET_TAG_ID, TARGET_TAG_SIZE_M,
                            tag_thickness_m=float(tagged.target_tag.T_mount_tag[2, 3]), frames=1)
    assert np.linalg.norm(got - np.asarray(xy)) < 1e-3


@needs_render
def test_a_tag_out_of_view_is_a_one_line_error(scene):
    tagged, m, d, cam = scene
    sim_scene.place_target_tag(m, d, (0.40, -0.20))  # outside the camera's view
    with pytest.raises(PerceptionError, match=r"target tag 6 .* not seen in 1 camera frames.*--target X Y"):
        locate_target_tag(cam, sim_scene.true_T_base_cam(m, d), TARGET_TAG_ID, TARGET_TAG_SIZE_M, frames=1)


def test_target_tag_id_taken_by_the_object_is_refused():
    with pytest.raises(ValueError, match="distinct"):
        sim_scene.build_tagged_scene("block", target_tag_id=0)


def test_target_tag_needs_the_camera_in_sim(tmp_path, capsys):
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--target-tag", "6", "--fast",
                          "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err == "error: --target-tag needs --perception camera (the tag is read from the camera image)"


def test_target_and_target_tag_together_are_refused_on_the_robot(tmp_path, capsys):
    rc = deploy_cli.main(["run", "--robot", "franka", "--velocity-scale", "0.5",
                          "--target", "0.5", "-0.1", "--target-tag", "6",
                          "--calibration", str(tmp_path / "c.json"), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "not both" in err and len(err.splitlines()) == 1


def _deploy_with_target_tag(tmp_path, x: str, y: str):
    """The scripted pusher deployed on the simulated robot through the rendered camera (a perfect
    calibration), the target read from tag 6 laid at (x, y). Returns (rc, run directory)."""
    from pushjax.real.handeye import HandEyeCalibration
    tagged = sim_scene.build_tagged_scene("block")
    m = tagged.scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    calib = tmp_path / "calib.json"
    HandEyeCalibration(T_base_cam=sim_scene.true_T_base_cam(m, d)).save(calib)
    deploy_cli.record_calibration_camera(calib, tagged.intrinsics)
    out = tmp_path / "run"
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "camera", "--calibration", str(calib),
                          "--target", x, y, "--target-tag", "6", "--fast", "--max-ticks", "160", "--out", str(out)])
    return rc, out


@needs_render
@pytest.mark.slow
def test_deploy_pushes_to_where_the_tag_lies(tmp_path, capsys):
    """The scripted pusher through the rendered camera, target from the tag laid at (0.54, -0.08):
    in line with the object's start, so the pusher needs no detour. (At (0.52, -0.08) on the
    synchronized arm the scripted pusher overshoots in y and walks round the object; the hand
    then hides the object's tag for > 3 frames and deploy stops safely: tag lost. NOTES.md,
    twenty-sixth session.)"""
    rc, out = _deploy_with_target_tag(tmp_path, "0.54", "-0.08")
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "target from tag 6: (0.540, -0.080) m" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["success"] is True and s["target_source"] == "tag" and s["target_tag_error_m"] < 2e-3
    assert np.allclose(s["target_xy"], [0.54, -0.08], atol=2e-3)


@needs_render
@pytest.mark.slow
def test_a_pusher_hiding_the_object_tag_stops_deploy_safely(tmp_path, capsys):
    """At (0.52, -0.08) the scripted pusher overshoots in y and walks round the object; the hand
    hides the object's tag for more than --max-lost-frames (3) frames: a safety stop, rc 1,
    with the cause in summary.json (not a push on a stale pose)."""
    rc, out = _deploy_with_target_tag(tmp_path, "0.52", "-0.08")
    capsys.readouterr()
    s = json.loads((out / "summary.json").read_text())
    assert rc == 1 and s["success"] is False and "tag lost" in s["cause"], s


def test_a_target_tag_id_the_simulated_object_uses_is_refused(tmp_path, capsys):
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "camera", "--target-tag", "2",
                          "--calibration", str(tmp_path / "c.json"), "--fast", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.startswith("error: --target-tag 2 is taken in the simulated scene") and "6" in err


def test_a_bad_object_file_is_not_blamed_on_the_target_tag(tmp_path, capsys):
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--object", str(tmp_path / "no.xml"),
                          "--fast", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "--target-tag" not in err and "no.xml" in err


def test_a_target_tag_id_shared_with_an_object_tag_is_refused_on_the_robot(tmp_path, capsys, franka_files):
    rc = deploy_cli.main(["run", "--robot", "franka", "--velocity-scale", "0.5",
                          *franka_files(object_tag_id=6), "--target-tag", "6",
                          "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    errors = [line for line in err.splitlines() if line.startswith("error:")]  # (after a calibration warning)
    assert rc == 2 and len(errors) == 1 and "also an object tag" in errors[0]


def test_fixed_target_policy_refuses_another_target(tmp_path, capsys):
    """checkpoints/contact does not observe the target: --target elsewhere would be ignored by the
    policy while d2 and success used it."""
    rc = deploy_cli.main(["run", "--checkpoint", FIXED_TARGET_POLICY, "--target", "0.35", "0.35", "--fast",
                          "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "trained for the fixed target (0.500, -0.100) m" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_fixed_target_policy_refuses_the_target_tag(tmp_path, capsys):
    rc = deploy_cli.main(["run", "--checkpoint", FIXED_TARGET_POLICY, "--perception", "camera", "--target-tag", "6",
                          "--fast", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "--target-tag moves the target" in err and len(err.splitlines()) == 1


def test_target_outside_the_training_targets_warns():
    from pushjax.real.deploy import check_target_for_policy
    task = dataclasses.replace(TaskConfig(), randomize_target=True)
    seen = []
    check_target_for_policy((0.50, -0.08), task, warn=seen.append)
    assert seen == []
    check_target_for_policy((0.62, 0.30), task, warn=seen.append)
    assert len(seen) == 1 and "outside the targets this policy trained on" in seen[0]
    check_target_for_policy(TaskConfig().target_xy_m, TaskConfig())   # a fixed-target policy's own target
