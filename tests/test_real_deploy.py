"""Deployment loop: fixed-rate clock, safety stops, calibration in the rendered scene,
a short scripted run, the shipped policy through the rendered camera, the CLI and its errors."""
import json
import pathlib
import time

# MUJOCO_GL: conftest.py sets osmesa where the library exists (forcing it here, at collection,
# leaked into every later test's subprocesses and broke them on machines without OSMesa).
import jax  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from pushjax.config import TaskConfig  # noqa: E402
from pushjax.policy import load_policy  # noqa: E402
from pushjax.real import cli as deploy_cli  # noqa: E402
from pushjax.real import sim_setup  # noqa: E402,F401
from pushjax.real.deploy import FixedRateClock, RunConfig, RunConfigError, RunLog, SafetyConfig, run_loop  # noqa: E402
from pushjax.real.sim_setup import make_sim_setup  # noqa: E402
from pushjax.real.perception import PerceptionError  # noqa: E402
from pushjax.real.pose_source import (CameraPoseSource, GroundTruthPoseSource, ObjectPose,  # noqa: E402
                                      OpenCVCamera, TagPoseEstimator, sim_object_tags)
from pushjax.real.robot import RobotError  # noqa: E402

TASK = TaskConfig()


def _can_render():
    try:
        import mujoco
        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1 1 .1' type='plane'/></worldbody></mujoco>")
        r = mujoco.Renderer(m, 32, 32)
        r.close()
        return True
    except Exception:
        return False


needs_render = pytest.mark.skipif(not _can_render(), reason="offscreen rendering unavailable: "
                                  "apt-get install libosmesa6 and set MUJOCO_GL=osmesa")


# --- clock -----------------------------------------------------------------------------------

def test_fixed_rate_clock_keeps_its_period():
    period = 0.02
    clock = FixedRateClock(period)
    start = time.monotonic()
    for k in range(15):
        time.sleep(0.005 + 0.004 * (k % 3))        # uneven work, under the period
        clock.wait()
    elapsed = time.monotonic() - start
    assert elapsed == pytest.approx(15 * period, abs=0.012)   # no drift from the work
    assert clock.overruns == 0


def test_fixed_rate_clock_overrun_skips_to_the_grid():
    period = 0.02
    clock = FixedRateClock(period)
    time.sleep(2.5 * period)
    clock.wait()
    assert clock.overruns == 1
    clock.wait()
    # Back on the t0 + k*period grid.
    assert (time.monotonic() - clock.t0) / period == pytest.approx(round((time.monotonic() - clock.t0) / period), abs=0.3)


def test_clock_restart_gives_the_loop_a_fresh_grid():
    """Start-up ticks (move_to_start's waypoints) and a slow setup before the loop must not
    push the loop's first deadline seconds away, nor count as its overruns."""
    t = [100.0]
    clock = FixedRateClock(0.05, now=lambda: t[0], sleep=lambda s: t.__setitem__(0, t[0] + s))
    for _ in range(40):                      # waypoints at 20 Hz
        clock.wait()
    t[0] += 3.0                              # locating the target, connecting, ...
    clock.wait()                             # one late tick before the loop
    clock.restart()
    assert clock.overruns == 0
    start = t[0]
    assert clock.wait() == pytest.approx(0.05)
    assert t[0] - start == pytest.approx(0.05)


def test_virtual_clock_restart_keeps_time_running():
    clock = FixedRateClock(0.05, realtime=False)
    for _ in range(10):
        clock.wait()
    before = clock.now()
    clock.restart()
    assert clock.now() == pytest.approx(before)
    clock.wait()
    assert clock.now() == pytest.approx(before + 0.05)


def test_virtual_clock_runs_fast():
    clock = FixedRateClock(0.05, realtime=False)
    t = time.monotonic()
    for _ in range(100):
        clock.wait()
    assert clock.now() == pytest.approx(5.0)
    assert time.monotonic() - t < 0.1


# --- loop with ground-truth poses ------------------------------------------------------------

@pytest.fixture(scope="module")
def setup():
    s = make_sim_setup("block", TASK, camera=False)
    yield s
    s.close()


def _episode(setup, key=0):
    setup.robot.reset_episode(jax.random.PRNGKey(key))
    return tuple(float(v) for v in setup.robot.params.target_xy)


class _Source:
    """Ground truth, with scripted faults after ``after`` ticks."""

    def __init__(self, sim, clock, after=5, mode="ok", age=0.0):
        self.gt, self.clock, self.after, self.mode, self.age, self.n = GroundTruthPoseSource(sim, clock.now), clock, after, mode, age, 0

    def get(self):
        self.n += 1
        p = self.gt.get()
        if self.n <= self.after or self.mode == "ok":
            return p
        if self.mode == "lost":
            return None
        if self.mode == "stale":
            return ObjectPose(p.xy, p.yaw, p.timestamp - self.age)
        if self.mode == "unreadable":
            raise PerceptionError("unreadable camera image (NoneType)")


def _run(setup, mode="ok", policy=None, cfg=None, **kw):
    target = _episode(setup)
    clock = FixedRateClock(TASK.control_dt, realtime=False)
    src = _Source(setup.robot, clock, mode=mode, **kw)
    log = RunLog(None, echo=False)
    res = run_loop(setup.robot, src, setup.controller, policy or load_policy("scripted", TASK), TASK, clock,
                   cfg or RunConfig(max_ticks=150, target_xy=target), log)
    return res, log


def test_short_run_succeeds_with_ground_truth(setup):
    res, log = _run(setup)
    assert res.success and res.cause.startswith("success")
    assert setup.robot.stopped
    assert np.linalg.norm(setup.robot.object_xy() - setup.robot.params.target_xy) < TASK.success_radius_m
    assert log.events[-1]["event"] == "stop" and len(log.ticks) == res.ticks
    assert np.median(res.compute_ms) < 20


def test_stale_pose_stops(setup):
    res, log = _run(setup, "stale", age=1.0)
    assert "stale pose" in res.cause and not res.success and res.ticks == 5 and setup.robot.stopped


def test_lost_tag_stops_after_max_lost_frames(setup):
    res, _ = _run(setup, "lost")
    assert "tag lost" in res.cause and res.ticks == 5 + 3 and setup.robot.stopped   # 3 frames tolerated


def test_unreadable_image_stops(setup):
    res, _ = _run(setup, "unreadable")
    assert "perception error" in res.cause and setup.robot.stopped


class _PushX:
    def act(self, obs, target):
        return np.array([1.0, 0.0, 0.0])


def test_workspace_clip(setup):
    safety = SafetyConfig(workspace_x_m=(0.30, 0.56), workspace_y_m=TASK.ee_y_range_m)
    res, log = _run(setup, policy=_PushX(), cfg=RunConfig(max_ticks=25, target_xy=_episode(setup), safety=safety))
    clips = [e for e in log.events if e["event"] == "workspace_clip"]
    assert clips and all(e["clipped_to"][0] <= 0.56 for e in clips)
    assert max(r["ee_target"][0] for r in log.ticks) <= 0.56
    assert max(r["pusher_xy"][0] for r in log.ticks) <= 0.56 + 0.005
    assert "time limit" in res.cause


class _Recorder:
    """Stands still and keeps every observation it was given."""

    def __init__(self):
        self.obs = []

    def act(self, obs, target):
        self.obs.append(np.asarray(obs))
        return np.zeros(3)


def test_loop_gives_a_yaw_policy_the_tag_poses_yaw(setup):
    import dataclasses

    task = dataclasses.replace(TASK, observe_object_yaw=True)
    target = _episode(setup)
    clock = FixedRateClock(task.control_dt, realtime=False)
    yaw = GroundTruthPoseSource(setup.robot, clock.now).get().yaw
    pol = _Recorder()
    run_loop(setup.robot, _Source(setup.robot, clock), setup.controller, pol, task, clock,
             RunConfig(max_ticks=3, target_xy=target), RunLog(None, echo=False))
    assert pol.obs and pol.obs[0].shape == (task.observation_size,)
    np.testing.assert_allclose(pol.obs[0][-2:], [np.cos(yaw), np.sin(yaw)], atol=1e-6)


def test_loop_gives_a_shape_policy_the_descriptor_of_the_footprint_at_the_tags_yaw(setup):
    import dataclasses

    from pushjax import footprint

    task = dataclasses.replace(TASK, observe_object_shape=8)
    target = _episode(setup)
    clock = FixedRateClock(task.control_dt, realtime=False)
    yaw = GroundTruthPoseSource(setup.robot, clock.now).get().yaw
    from pushjax.scene import build_scene
    fp = build_scene(setup.robot.core.scene.object_name).ids.footprint_xy  # the object file's (no tags)
    with pytest.raises(RunConfigError, match="--object FILE"):  # no footprint: refused before moving
        run_loop(setup.robot, _Source(setup.robot, clock), setup.controller, _Recorder(), task, clock,
                 RunConfig(max_ticks=3, target_xy=target), RunLog(None, echo=False))
    pol = _Recorder()
    run_loop(setup.robot, _Source(setup.robot, clock), setup.controller, pol, task, clock,
             RunConfig(max_ticks=3, target_xy=target, object_footprint_xy=fp), RunLog(None, echo=False))
    assert pol.obs[0].shape == (task.observation_size,)
    np.testing.assert_allclose(pol.obs[0][-8:], footprint.support(fp, yaw, 8, np), atol=1e-6)


def test_loop_warns_when_a_yaw_policy_starts_at_an_unseen_yaw(setup):
    import dataclasses

    task = dataclasses.replace(TASK, observe_object_yaw=True)
    target = _episode(setup)
    clock = FixedRateClock(task.control_dt, realtime=False)
    yaw = GroundTruthPoseSource(setup.robot, clock.now).get().yaw

    def warnings_for(trained):
        log = RunLog(None, echo=False)
        run_loop(setup.robot, _Source(setup.robot, clock), setup.controller, _Recorder(), task, clock,
                 RunConfig(max_ticks=2, target_xy=target, trained_yaw_range_rad=trained), log)
        return [e for e in log.events if e["event"] == "warning"]

    assert warnings_for((yaw - 0.1, yaw + 0.1)) == []                          # a start like training's
    (w,) = warnings_for((yaw + 1.0, yaw + 1.2))                                # 1 rad away from them
    assert "yaw" in w["message"] and "training" in w["message"]
    assert warnings_for(None) == []                                            # no range: no check


class _CtrlC:
    def act(self, obs, target):
        raise KeyboardInterrupt


def test_ctrl_c_stops(setup):
    res, log = _run(setup, policy=_CtrlC())
    assert res.cause == "interrupted (Ctrl-C)" and setup.robot.stopped
    assert log.events[-1]["cause"] == "interrupted (Ctrl-C)"


class _DeadRobot:
    def __init__(self, sim):
        self.sim, self.stopped = sim, False

    def read_joints(self):
        raise RobotError("Franka at 10.0.0.1 did not answer a joint-state read: timeout")

    def command_joints(self, q):
        pass

    def stop(self):
        self.stopped = True

    def close(self):
        pass


def test_robot_not_answering_stops(setup):
    _episode(setup)
    clock = FixedRateClock(TASK.control_dt, realtime=False)
    robot = _DeadRobot(setup.robot)
    res = run_loop(robot, GroundTruthPoseSource(setup.robot, clock.now), setup.controller,
                   load_policy("scripted", TASK), TASK, clock, RunConfig(max_ticks=10))
    assert res.cause.startswith("robot error") and "did not answer" in res.cause and robot.stopped


def test_unreachable_target_stops(setup):
    from dataclasses import replace
    far = replace(TASK, ee_x_range_m=(0.3, 1.5))
    safety = SafetyConfig(workspace_x_m=(0.3, 1.5), workspace_y_m=TASK.ee_y_range_m, workspace_margin_m=1.0)
    target = _episode(setup)
    clock = FixedRateClock(TASK.control_dt, realtime=False)
    res = run_loop(setup.robot, GroundTruthPoseSource(setup.robot, clock.now), setup.controller, _PushX(), far, clock,
                   RunConfig(max_ticks=200, target_xy=target, safety=safety))
    assert res.cause.startswith("unreachable target") and setup.robot.stopped


# --- CLI and bad inputs ----------------------------------------------------------------------

def test_cli_run_truth_writes_logs_and_plot(tmp_path, capsys):
    out = tmp_path / "run"
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--fast", "--out", str(out),
                      "--max-ticks", "150"])
    assert rc == 0, capsys.readouterr().err
    rows = [json.loads(line) for line in (out / "ticks.jsonl").read_text().splitlines()]
    assert rows and {"d2", "action", "compute_ms"} <= set(rows[0])
    assert (out / "fig12.png").stat().st_size > 1000
    assert json.loads((out / "summary.json").read_text())["success"] is True


@pytest.mark.parametrize("content,match", [(None, "not found"), ("{not json", "not valid JSON"),
                                           ('{"format_version": 1}', "missing keys")])
def test_cli_bad_calibration(tmp_path, capsys, content, match):
    path = tmp_path / "calib.json"
    if content is not None:
        path.write_text(content)
    rc = deploy_cli.main(["run", "--robot", "sim", "--calibration", str(path), "--fast", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.startswith("error: ") and match in err and len(err.splitlines()) == 1


def test_cli_bad_checkpoint(tmp_path, capsys):
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--checkpoint", str(tmp_path), "--fast",
                          "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "is neither a checkpoint" in err and len(err.splitlines()) == 1  # as eval.py says it


def test_cli_missing_calibration_argument(capsys):
    rc = deploy_cli.main(["run", "--robot", "sim", "--fast"])
    assert rc == 2 and "--calibration" in capsys.readouterr().err


def test_no_camera():
    from pushjax.real.perception import CameraIntrinsics
    with pytest.raises(PerceptionError, match="no camera"):
        OpenCVCamera("/dev/does-not-exist", CameraIntrinsics.from_fovy(45, 640, 480))


def test_franka_cli_without_franky(tmp_path, capsys, franka_files):
    import importlib.util
    if importlib.util.find_spec("franky") is not None:
        pytest.skip("franky installed")
    rc = deploy_cli.main(["run", "--robot", "franka", "--velocity-scale", "0.5",
                          *franka_files(), "--camera", "/dev/does-not-exist",
                          "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and ("no camera" in err or "pip install pushjax[franka]" in err)


# --- rendered perception and calibration (slow: rendering on CPU) ------------------------------

@pytest.fixture(scope="module")
def cam_setup():
    if not _can_render():
        pytest.skip("offscreen rendering unavailable")
    box = {}
    s = make_sim_setup("block", TASK, clock=lambda: box["clock"].now())
    s.clock_box = box
    yield s
    s.close()


@needs_render
@pytest.mark.slow
def test_calibration_recovers_camera(cam_setup):
    from pushjax.real.sim_scene import true_T_base_cam
    from pushjax.real.transforms import rotation_angle_deg
    cam_setup.clock_box["clock"] = FixedRateClock(0.05, realtime=False)
    cam_setup.robot.reset_to(cam_setup.robot.core.q_home)
    calib = sim_setup.calibrate_sim(cam_setup, n_poses=8, log=lambda m: None)
    T = true_T_base_cam(cam_setup.robot.model, cam_setup.robot.data)
    assert np.linalg.norm(calib.T_base_cam[:3, 3] - T[:3, 3]) < 0.005
    assert rotation_angle_deg(calib.T_base_cam, T) < 0.5
    cam_setup.calib = calib


@needs_render
@pytest.mark.slow
def test_deploy_with_rendered_camera_succeeds(cam_setup):
    calib = getattr(cam_setup, "calib", None)
    if calib is None:
        pytest.skip("needs the calibration test")
    cam_setup.robot.reset_episode(jax.random.PRNGKey(7))
    target = tuple(float(v) for v in cam_setup.robot.params.target_xy)
    clock = FixedRateClock(TASK.control_dt, realtime=False)
    cam_setup.clock_box["clock"] = clock
    est = TagPoseEstimator(calib.T_base_cam, cam_setup.camera.intrinsics, sim_object_tags(cam_setup.tagged),
                           refine_edges=False)
    shipped = pathlib.Path(__file__).resolve().parent.parent / "checkpoints" / "contact"  # the trained policy
    res = run_loop(cam_setup.robot, CameraPoseSource(cam_setup.camera, est), cam_setup.controller,
                   load_policy(shipped, TASK), TASK, clock, RunConfig(max_ticks=150, target_xy=target))
    assert res.success, res.cause
    assert np.linalg.norm(cam_setup.robot.object_xy() - np.array(target)) < TASK.success_radius_m


@needs_render
def test_rendered_pose_estimate_is_accurate(cam_setup):
    from pushjax.real.sim_scene import true_T_base_cam
    r = cam_setup.robot
    r.reset_episode(jax.random.PRNGKey(3))
    cam_setup.clock_box["clock"] = FixedRateClock(0.05, realtime=False)
    # Perception accuracy given the camera pose (the loop itself uses the calibrated pose).
    est = TagPoseEstimator(true_T_base_cam(r.model, r.data), cam_setup.camera.intrinsics,
                           sim_object_tags(cam_setup.tagged), refine_edges=False)
    pose = CameraPoseSource(cam_setup.camera, est).get()
    assert pose is not None and np.linalg.norm(pose.xy - r.object_xy()) < 0.002


class _LaggingArm:
    """A robot whose joints close half the gap to the last command per read (asynchronous
    motions that lag their waypoints), or never move (``stuck``)."""

    def __init__(self, stuck=False):
        self.q, self.cmd, self.stuck, self.stopped = np.zeros(7), np.zeros(7), stuck, False

    def read_joints(self):
        if not self.stuck:
            self.q = self.q + 0.5 * (self.cmd - self.q)
        return self.q.copy()

    def command_joints(self, q):
        self.cmd = np.asarray(q, float)

    def stop(self):
        self.stopped = True


class _Planner:
    def target_pose(self, xyz):
        return None, None

    def plan_to_pose(self, q, p, R, max_ticks):
        return [np.full(7, 0.1 * (k + 1)) for k in range(5)]


def test_move_to_start_waits_for_a_lagging_arm():
    from pushjax.real.deploy import move_to_start
    arm, clock = _LaggingArm(), FixedRateClock(0.05, realtime=False)
    move_to_start(arm, _Planner(), TASK, clock)
    assert np.max(np.abs(arm.q - 0.5)) < 0.01 and clock.k > 5      # there, after more ticks than waypoints
    assert not arm.stopped


def test_move_to_start_gives_up_on_an_arm_that_does_not_move():
    from pushjax.real.deploy import move_to_start
    arm = _LaggingArm(stuck=True)
    with pytest.raises(RobotError, match="did not reach the start pose"):
        move_to_start(arm, _Planner(), TASK, FixedRateClock(0.05, realtime=False), settle_ticks=10)
    assert arm.stopped
