"""Deploy-loop safety stops (object workspace, target, frozen pose, policy error, joint limits),
the CLI's summary and exit codes on every failure, the robot model check against Franka's
kinematics, and calibration files from another camera.

Loop tests drive SimFranka (C MuJoCo, ground truth or small fake pose sources) with tiny
scripted policies; CLI tests monkeypatch the session so each failure is staged in a few ticks."""
import contextlib
import json
import math

import jax
import numpy as np
import pytest

from pushjax.config import TaskConfig
from pushjax.policy import load_policy
from pushjax.real import cli as deploy_cli
from pushjax.real import deploy, robot_model
from pushjax.real.deploy import (FixedRateClock, FrozenPoseDetector, RunConfig, RunConfigError, RunLog,
                                 SafetyConfig, run_loop)
from pushjax.real.sim_setup import make_sim_setup
from pushjax.real.handeye import HandEyeCalibration
from pushjax.real.perception import CameraIntrinsics, PerceptionError
from pushjax.real.pose_source import GroundTruthPoseSource, ObjectPose
from pushjax.real.robot_model import RobotModelError

TASK = TaskConfig()
PANDA_XML = robot_model.PANDA_XML
TARGET = (0.50, -0.10)                       # inside the object workspace
OUTSIDE_TARGET = (0.85, -0.10)               # the example: beyond x = 0.72
N_FROZEN = deploy.FROZEN_POSE_TICKS


# --- fixtures and helpers --------------------------------------------------------------------

@pytest.fixture(scope="module")
def setup():
    s = make_sim_setup("block", TASK, camera=False)
    yield s
    s.close()


def _clock():
    return FixedRateClock(TASK.control_dt, realtime=False)


def _episode(setup, key=0):
    setup.robot.reset_episode(jax.random.PRNGKey(key))
    return tuple(float(v) for v in setup.robot.params.target_xy)


def _place(robot, pusher_xy, object_xy):
    """Arm at rest with the pusher at ``pusher_xy`` (m, neutral yaw), the block upright at ``object_xy``."""
    q = np.asarray(robot.core.start_q(np.asarray(pusher_xy, np.float32)), np.float64)
    robot.reset_to(q, object_xy=object_xy, target_xy=TARGET)


def _loop(setup, source, policy, clock, max_ticks=40, target=TARGET, log=None):
    """run_loop on the module's SimFranka with default safety settings; (RunResult, RunLog)."""
    log = log or RunLog(None, echo=False)
    cfg = RunConfig(max_ticks=max_ticks, target_xy=target, safety=SafetyConfig())
    return run_loop(setup.robot, source, setup.controller, policy, TASK, clock, cfg, log), log


class _Const:
    """A constant action, e.g. [1, 0, 0]: push along +x at full speed."""

    def __init__(self, action):
        self.action = np.asarray(action, float)

    def act(self, obs, target):
        return self.action


class _PushThrough:
    """Full speed toward the perceived object's centre (keeps pushing it along, past any target)."""

    def act(self, obs, target):
        d = np.asarray(obs[3:5], float) - np.asarray(obs[5:7], float)     # object xy - pusher xy
        return np.array([*(d / max(np.max(np.abs(d)), 1e-9)), 0.0])


class _Wiggle:
    """Back and forth along x by 1 cm a tick: always commanded to move, never far from where it started."""

    def __init__(self):
        self.k = 0

    def act(self, obs, target):
        self.k += 1
        return np.array([0.5 if self.k % 2 else -0.5, 0.0, 0.0])


class _Orbit:
    """Circles the perceived object at ``radius_m``, about 1 cm a tick: always commanded to move,
    always at that distance from the (perceived) object."""

    STEP_M = 0.01

    def __init__(self, radius_m=0.04):
        self.radius_m = radius_m

    def act(self, obs, target):
        obj, pusher = np.asarray(obs[3:5], float), np.asarray(obs[5:7], float)
        ang = math.atan2(*(pusher - obj)[::-1]) + self.STEP_M / self.radius_m
        goal = obj + self.radius_m * np.array([math.cos(ang), math.sin(ang)])
        return np.array([*np.clip((goal - pusher) / TASK.max_dxy_m, -1, 1), 0.0])


class _Raises:
    def act(self, obs, target):
        raise RuntimeError("policy weights are corrupt\nsecond line of detail")


class _FixedPose:
    """A pose source stuck on one pose (exact repeats) with fresh timestamps."""

    def __init__(self, xy, clock, yaw=0.0):
        self.xy, self.yaw, self.clock = np.asarray(xy, float), float(yaw), clock

    def get(self):
        return ObjectPose(self.xy.copy(), self.yaw, self.clock.now())


class _FreezeAfter:
    """Ground truth for ``after`` ticks, then that last pose repeated with fresh timestamps."""

    def __init__(self, sim, clock, after=1):
        self.gt, self.clock, self.after, self.n, self.last = GroundTruthPoseSource(sim, clock.now), clock, after, 0, None

    def get(self):
        self.n += 1
        if self.n <= self.after:
            self.last = self.gt.get()
            return self.last
        return ObjectPose(self.last.xy.copy(), self.last.yaw, self.clock.now())


def _pusher_xy(robot, controller):
    """Pusher xy (m) from FK of the measured joints."""
    return np.asarray(controller.view(robot.read_joints(), (0.0, 0.0), TARGET, 0.0).pusher_xy, float)


# --- (a) object outside the object workspace -------------------------------------------------

def test_object_pushed_out_of_the_workspace_stops(setup):
    _place(setup.robot, (0.45, 0.15), (0.55, 0.15))
    clock = _clock()
    res, log = _loop(setup, GroundTruthPoseSource(setup.robot, clock.now), _PushThrough(), clock, max_ticks=60)
    assert res.cause.startswith("object left the workspace"), res.cause
    assert setup.robot.stopped and res.ticks < 60
    assert setup.robot.object_xy()[0] > TASK.object_x_range_m[1] - 0.01   # it really was at the edge
    assert log.events[-1]["event"] == "stop" and log.events[-1]["cause"] == res.cause


def test_object_outside_the_workspace_at_start_is_never_commanded(setup):
    _place(setup.robot, (0.50, 0.30), (0.50, 0.45))     # y beyond 0.40
    clock = _clock()
    res, _ = _loop(setup, GroundTruthPoseSource(setup.robot, clock.now), _Const([0, 0, 0]), clock)
    assert res.cause.startswith("object left the workspace") and res.ticks == 0
    assert setup.robot.ticks == 0                                          # no command was sent


# --- (b) target outside the workspace ----------------------------------------------------------

def test_target_outside_the_workspace_is_rejected_before_moving(setup):
    _episode(setup)
    log, clock = RunLog(None, echo=False), _clock()
    with pytest.raises(RunConfigError, match=r"outside the object workspace") as exc:
        _loop(setup, GroundTruthPoseSource(setup.robot, clock.now), _Const([1, 0, 0]), clock, target=OUTSIDE_TARGET,
              log=log)
    assert len(str(exc.value).splitlines()) == 1
    assert setup.robot.ticks == 0 and log.events[-1]["event"] == "rejected"


def test_target_within_the_success_radius_of_the_edge_is_rejected():
    x_max = TASK.object_x_range_m[1]
    with pytest.raises(RunConfigError):
        deploy.validate_target((x_max - 0.5 * TASK.success_radius_m, 0.0), TASK)
    assert np.allclose(deploy.validate_target((x_max - 1.5 * TASK.success_radius_m, 0.0), TASK),
                       (x_max - 1.5 * TASK.success_radius_m, 0.0))


def test_cli_target_outside_the_workspace(tmp_path, capsys, monkeypatch):
    opened = []
    monkeypatch.setattr(deploy_cli, "make_sim_setup", lambda *a, **k: opened.append(1))
    out = tmp_path / "run"
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--fast", "--out", str(out),
                      "--target", *map(str, OUTSIDE_TARGET)])
    err = capsys.readouterr().err.strip()
    assert rc == deploy.EXIT_ERROR and err.startswith("error: target (0.850, -0.100) m is outside")
    assert len(err.splitlines()) == 1
    assert not opened and not out.exists()          # no robot was made, nothing ran


# --- (c) frozen pose -------------------------------------------------------------------------

def test_frozen_pose_while_pushing_stops(setup):
    target = _episode(setup)
    clock = _clock()
    res, _ = _loop(setup, _FreezeAfter(setup.robot, clock), load_policy("scripted", TASK), clock, max_ticks=150,
                   target=target)
    assert res.cause.startswith("frozen pose"), res.cause
    assert setup.robot.stopped and res.ticks >= N_FROZEN


def test_frozen_pose_needs_the_pusher_in_contact_range(setup):
    _place(setup.robot, (0.50, 0.30), (0.50, 0.15))
    clock = _clock()
    far = _pusher_xy(setup.robot, setup.controller) + [0.0, -0.20]   # exactly repeated, 20 cm away (resting)
    res, log = _loop(setup, _FixedPose(far, clock), _Wiggle(), clock, max_ticks=3 * N_FROZEN)
    assert res.cause.startswith("time limit"), res.cause
    assert min(r["d1"] for r in log.ticks) > deploy.FROZEN_CONTACT_D1_M      # it never came near


def test_frozen_pose_needs_a_commanded_motion(setup):
    _place(setup.robot, (0.50, 0.30), (0.50, 0.15))
    clock = _clock()
    near = _pusher_xy(setup.robot, setup.controller) + [0.0, -0.05]  # in contact range, but holding still
    res, _ = _loop(setup, _FixedPose(near, clock), _Const([0, 0, 0]), clock, max_ticks=3 * N_FROZEN)
    assert res.cause.startswith("time limit"), res.cause


def test_frozen_pose_in_contact_range_and_moving_stops_after_n_ticks(setup):
    _place(setup.robot, (0.50, 0.30), (0.50, 0.15))
    clock = _clock()
    near = _pusher_xy(setup.robot, setup.controller) + [0.0, -0.05]
    res, _ = _loop(setup, _FixedPose(near, clock), _Orbit(), clock, max_ticks=3 * N_FROZEN)
    assert res.cause.startswith("frozen pose"), res.cause
    assert res.ticks == N_FROZEN                     # tick 0 has nothing to compare; ticks 1..N count


def test_frozen_detector_resets_on_a_changed_pose():
    det = FrozenPoseDetector(n_ticks=3, contact_d1_m=0.06, min_step_m=0.002)
    pose = ObjectPose(np.array([0.5, 0.1]), 0.0, 0.0)
    moved = ObjectPose(np.array([0.5, 0.1 + 1e-12]), 0.0, 0.05)
    trips = []
    for p in (pose, pose, pose, moved, moved, moved):
        trips.append(det.update(p, 0.04))
        det.commanded(0.01)
    assert trips == [False, False, False, False, False, False]
    assert det.update(moved, 0.04) is True


# --- (d) policy exception --------------------------------------------------------------------

def test_policy_exception_stops_with_its_first_line(setup, capsys):
    _episode(setup)
    clock = _clock()
    res, log = _loop(setup, GroundTruthPoseSource(setup.robot, clock.now), _Raises(), clock)
    assert res.cause == "policy error: RuntimeError: policy weights are corrupt"
    assert setup.robot.stopped and setup.robot.ticks == 0
    assert log.events[-1]["cause"] == res.cause
    assert "Traceback" not in capsys.readouterr().err


def test_unexpected_error_stops_cleanly(setup):
    class _BadSource:
        def get(self):
            raise ValueError("driver returned garbage")
    _episode(setup)
    res, log = _loop(setup, _BadSource(), _Const([0, 0, 0]), _clock())
    assert res.cause == "unexpected error: ValueError: driver returned garbage" and setup.robot.stopped
    assert "Traceback" in next(e for e in log.events if e["event"] == "error")["traceback"]


# --- (e) joint limits ------------------------------------------------------------------------

def test_joint_near_its_limit_stops_before_any_command(setup):
    _episode(setup)
    q = setup.robot.read_joints()
    lower, upper = deploy.arm_joint_limits(setup.controller)
    q[6] = upper[6] - 0.5 * deploy.JOINT_LIMIT_MARGIN_RAD
    setup.robot.reset_to(q, object_xy=setup.robot.object_xy(), target_xy=TARGET)
    clock = _clock()
    res, _ = _loop(setup, GroundTruthPoseSource(setup.robot, clock.now), _Const([0, 0, 0]), clock)
    assert res.cause.startswith("joint limit: measured joint7"), res.cause
    assert setup.robot.stopped and setup.robot.ticks == 0


def test_commanded_joint_near_its_limit_stops():
    lower, upper = np.full(7, -1.0), np.full(7, 1.0)
    q = np.zeros(7)
    deploy.check_joint_margin(q, lower, upper, 0.05, "commanded")           # well inside: fine
    q[3] = -0.97
    with pytest.raises(deploy.StopRequest, match=r"commanded joint4 at -0.970 rad"):
        deploy.check_joint_margin(q, lower, upper, 0.05, "commanded")


def test_joint_limits_come_from_the_arm_model(setup):
    lower, upper = deploy.arm_joint_limits(setup.controller)
    m = setup.controller.model
    assert np.allclose(lower, [m.jnt_range[m.joint(f"joint{i}").id, 0] for i in range(1, 8)])
    assert upper[5] == pytest.approx(3.7525) and lower[3] == pytest.approx(-3.0718)


# --- the CLI: summary.json and a non-zero exit on every failure -------------------------------

def _stage_object_out(session):
    _place(session.robot, (0.45, 0.15), (0.55, 0.15))


def _stage_frozen(session):
    _place(session.robot, (0.50, 0.30), (0.50, 0.15))
    near = _pusher_xy(session.robot, session.controller) + [0.0, -0.05]
    session.source = _FixedPose(near, session.clock)


def _stage_joint_limit(session):
    q = session.robot.read_joints()
    q[6] = robot_model.FRANKA_Q_UPPER[6] - 0.01
    session.robot.reset_to(q, object_xy=session.robot.object_xy(), target_xy=TARGET)


@pytest.mark.parametrize("stage,policy,cause", [
    (_stage_object_out, _PushThrough(), "object left the workspace"),
    (_stage_frozen, _Orbit(), "frozen pose"),
    (None, _Raises(), "policy error: RuntimeError: policy weights are corrupt"),
    (_stage_joint_limit, _Const([0, 0, 0]), "joint limit"),
], ids=["object_out", "frozen", "policy_error", "joint_limit"])
def test_cli_safety_stop_writes_summary_and_fails(tmp_path, capsys, monkeypatch, stage, policy, cause):
    monkeypatch.setattr(deploy_cli, "_task_and_policy", lambda checkpoint: (TASK, policy, None))
    real_open = deploy_cli._open_sim

    def open_staged(*a, **k):
        session = real_open(*a, **k)
        if stage is not None:
            stage(session)
        return session
    monkeypatch.setattr(deploy_cli, "_open_sim", open_staged)
    out = tmp_path / "run"
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--fast", "--out", str(out),
                      "--max-ticks", "60", "--target", *map(str, TARGET), "--robot-xml", str(PANDA_XML)])
    summary = json.loads((out / "summary.json").read_text())
    assert rc == deploy.EXIT_FAILED and summary["cause"].startswith(cause) and summary["success"] is False
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert events[-1]["event"] == "stop" and events[-1]["cause"] == summary["cause"]
    assert "Traceback" not in capsys.readouterr().err


def test_cli_setup_error_still_writes_summary(tmp_path, capsys, monkeypatch):
    def broken_setup(*a, **k):
        raise PerceptionError("cannot create an offscreen renderer (no display)")
    monkeypatch.setattr(deploy_cli, "make_sim_setup", broken_setup)
    out = tmp_path / "run"
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--fast", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == deploy.EXIT_ERROR and err == "error: cannot create an offscreen renderer (no display)"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cause"] == "error: PerceptionError: cannot create an offscreen renderer (no display)"
    assert summary["success"] is False and summary["ticks"] == 0


# --- robot model: Franka's published kinematics ---------------------------------------------

def _quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def _panda_variant(tmp_path, name, old, new):
    """A copy of mjcf/panda.xml with one edit, written to ``tmp_path/name``."""
    text = PANDA_XML.read_text()
    assert text.count(old) == 1, old
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


def test_franka_dh_ready_pose_tcp():
    # Franka's ready pose puts the hand TCP at (0.307, 0, 0.487) m pointing down, hand x forward.
    T_base_tcp = robot_model.franka_T_base_flange(robot_model.READY_Q) @ robot_model.rot_z(robot_model.HAND_YAW_RAD) \
        @ robot_model.trans(z_m=0.1034)
    assert np.allclose(T_base_tcp[:3, 3], [0.3069, 0.0, 0.4869], atol=2e-4)
    assert np.allclose(T_base_tcp[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-9)


def test_panda_xml_matches_franka():
    model = robot_model.load_robot_model(PANDA_XML)
    assert robot_model.kinematics_mismatch(model) is None


def test_joint6_offset_is_rejected(tmp_path):
    path = _panda_variant(tmp_path, "j6.xml", '<joint name="joint6" range',
                          f'<joint name="joint6" ref="{math.pi / 2}" range')
    with pytest.raises(RobotModelError, match=r"joint6's zero is off.*-90\.0 deg") as exc:
        robot_model.load_robot_model(path)
    assert len(str(exc.value).splitlines()) == 1


def test_joint7_offset_is_rejected(tmp_path):
    rx = (math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0)                 # link7's DH rotation, Rx(pi/2)
    rz = (math.cos(math.pi / 8), 0.0, 0.0, math.sin(math.pi / 8))   # then an extra pi/4 about z
    quat = " ".join(f"{v:.8f}" for v in _quat_mul(rx, rz))
    path = _panda_variant(tmp_path, "j7.xml", '<body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0"',
                          f'<body name="link7" pos="0.088 0 0" quat="{quat}"')
    with pytest.raises(RobotModelError, match=r"joint7's zero is off.*\+45\.0 deg"):
        robot_model.load_robot_model(path)


def test_reversed_joint_axis_is_named(tmp_path):
    path = _panda_variant(tmp_path, "j3.xml", '<joint name="joint3"/>', '<joint name="joint3" axis="0 0 -1"/>')
    with pytest.raises(RobotModelError, match=r"joint3 turns the other way"):
        robot_model.load_robot_model(path)


def test_model_without_pusher_site_is_rejected(tmp_path):
    path = _panda_variant(tmp_path, "nopusher.xml", '<site name="pusher"', '<site name="tcp"')
    with pytest.raises(RobotModelError, match=r"has no site 'pusher'") as exc:
        robot_model.load_robot_model(path)
    assert len(str(exc.value).splitlines()) == 1


def test_model_without_a_panda_joint_is_rejected(tmp_path):
    path = _panda_variant(tmp_path, "noj5.xml", '<joint name="joint5"/>', '<joint name="wrist_roll"/>')
    with pytest.raises(RobotModelError, match=r"has no joint\(s\) joint5"):
        robot_model.load_robot_model(path)


def test_model_with_wider_joint_range_is_rejected(tmp_path):
    path = _panda_variant(tmp_path, "wide.xml", '<joint name="joint1"/>', '<joint name="joint1" range="-3.1 3.1"/>')
    with pytest.raises(RobotModelError, match=r"joint1's range .* exceeds Franka's"):
        robot_model.load_robot_model(path)


@pytest.mark.parametrize("command", ["run", "calibrate"])
def test_cli_robot_xml_with_wrong_zeros(tmp_path, capsys, monkeypatch, command):
    opened = []
    monkeypatch.setattr(deploy_cli, "make_sim_setup", lambda *a, **k: opened.append(1))
    path = _panda_variant(tmp_path, "j6.xml", '<joint name="joint6" range',
                          f'<joint name="joint6" ref="{math.pi / 2}" range')
    args = ["--perception", "truth", "--fast", "--out", str(tmp_path / "o")] if command == "run" else \
        ["--out", str(tmp_path / "c.json")]
    rc = deploy_cli.main([command, "--robot", "sim", "--robot-xml", str(path), *args])
    err = capsys.readouterr().err.strip()
    assert rc == deploy.EXIT_ERROR and "joint6" in err and len(err.splitlines()) == 1
    assert not opened


# --- calibration from another camera -----------------------------------------------------------

INTR = CameraIntrinsics(fx=500.0, fy=500.0, cx=319.5, cy=239.5, width=640, height=480)


def _calibration(tmp_path, intr=None):
    path = HandEyeCalibration(T_base_cam=np.eye(4)).save(tmp_path / "calib.json")
    if intr is not None:
        deploy_cli.record_calibration_camera(path, intr)
    return path


def test_recorded_camera_is_kept_by_the_calibration_file(tmp_path):
    path = _calibration(tmp_path, INTR)
    assert np.allclose(HandEyeCalibration.load(path).T_base_cam, np.eye(4))   # still a valid calibration
    assert deploy_cli.check_calibration_camera(path, INTR) is True


def test_calibration_from_another_camera_is_refused(tmp_path):
    path = _calibration(tmp_path, CameraIntrinsics(900.0, 900.0, 639.5, 359.5, 1280, 720))
    with pytest.raises(deploy_cli.CliError, match=r"made with another camera \(1280x720 px"):
        deploy_cli.check_calibration_camera(path, INTR)


def test_calibration_without_a_recorded_camera_warns(tmp_path, capsys):
    assert deploy_cli.check_calibration_camera(_calibration(tmp_path), INTR) is False
    assert "does not record its camera" in capsys.readouterr().err


def test_cli_franka_refuses_a_calibration_from_another_camera(tmp_path, capsys):
    calib = _calibration(tmp_path, CameraIntrinsics(900.0, 900.0, 639.5, 359.5, 1280, 720))
    (tmp_path / "intr.json").write_text(json.dumps({"fx": INTR.fx, "fy": INTR.fy, "cx": INTR.cx, "cy": INTR.cy,
                                                    "width": INTR.width, "height": INTR.height}))
    (tmp_path / "tags.json").write_text(json.dumps([{"tag_id": 0, "size_m": 0.03, "T_tag_object": np.eye(4).tolist(),
                                                     "center_height_m": 0.04}]))
    out = tmp_path / "run"
    rc = deploy_cli.main(["run", "--robot", "franka", "--velocity-scale", "0.5",
                          "--calibration", str(calib), "--intrinsics",
                      str(tmp_path / "intr.json"), "--object-tags", str(tmp_path / "tags.json"),
                      "--camera", "/dev/does-not-exist", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == deploy.EXIT_ERROR and err.startswith("error: calibration file") and "another camera" in err
    assert len(err.splitlines()) == 1 and not out.exists()       # refused before the camera or robot opened


def test_run_refuses_to_overwrite_a_previous_run(tmp_path, capsys):
    out = tmp_path / "deploy"
    out.mkdir()
    (out / "summary.json").write_text('{"cause": "earlier run"}')
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--fast", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == deploy.EXIT_ERROR and "--overwrite" in err and len(err.splitlines()) == 1
    assert (out / "summary.json").read_text() == '{"cause": "earlier run"}'


# --- bad --out and option values: one line, before anything is opened or written ------------------

def _refused(capsys, argv, monkeypatch, expect: str):
    """``argv`` fails with one line holding ``expect`` (argparse errors exit, the CLI's return 2),
    and no simulated robot was made."""
    opened = []
    monkeypatch.setattr(deploy_cli, "make_sim_setup", lambda *a, **k: opened.append(1))
    with pytest.raises(SystemExit) if expect.startswith("argument") else contextlib.nullcontext() as exited:
        assert deploy_cli.main(argv) == deploy.EXIT_ERROR
    if exited is not None:
        assert exited.value.code == deploy.EXIT_ERROR
    err = capsys.readouterr().err.strip()
    assert expect in err and len(err.splitlines()) == 1, err
    assert not opened


def test_cli_run_out_is_a_file(tmp_path, capsys, monkeypatch):
    f = tmp_path / "afile"
    f.write_text("keep me")
    _refused(capsys, ["run", "--perception", "truth", "--fast", "--out", str(f)], monkeypatch, "is a file")
    assert f.read_text() == "keep me"


def test_cli_calibrate_out_is_a_directory(tmp_path, capsys, monkeypatch):
    _refused(capsys, ["calibrate", "--out", str(tmp_path)], monkeypatch, "is a directory")


def test_cli_calibrate_keeps_an_existing_calibration(tmp_path, capsys, monkeypatch):
    f = tmp_path / "calib.json"
    f.write_text("{}")
    _refused(capsys, ["calibrate", "--out", str(f)], monkeypatch, "pass --overwrite")
    assert f.read_text() == "{}"


def test_cli_bad_object_file_fails_before_the_log(tmp_path, capsys, monkeypatch):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body name='object'><geom type='cylinder' size='.03 .02'/></body>"
                   "</worldbody></mujoco>")
    out = tmp_path / "o"
    opened = []
    monkeypatch.setattr(deploy_cli, "make_sim_setup", lambda *a, **k: opened.append(1))
    rc = deploy_cli.main(["run", "--perception", "truth", "--fast", "--object", str(bad), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == deploy.EXIT_ERROR and len(err.splitlines()) == 1 and not opened
    assert not out.exists()        # no error summary.json that would make the retry need --overwrite


@pytest.mark.parametrize("argv, expect", [
    (["--seed", "-1"], "argument --seed: must be in [0, 4294967295]"),
    (["--episode", str(2**64)], "argument --episode: must be in [0, 4294967295]"),
    (["--joint-noise", "nan"], "argument --joint-noise: must be a finite number >= 0"),
    (["--velocity-scale", "2"], "argument --velocity-scale: must be in (0, 1]"),
    (["--latency-ticks", "-1"], "argument --latency-ticks: must be >= 0"),
    (["--max-ticks", "0"], "argument --max-ticks: must be >= 1"),
    (["--pose-timeout", "0"], "argument --pose-timeout: must be > 0"),
])
def test_cli_bad_option_values(tmp_path, capsys, monkeypatch, argv, expect):
    _refused(capsys, ["run", "--perception", "truth", "--fast", "--out", str(tmp_path / "o"), *argv],
             monkeypatch, expect)
    assert not (tmp_path / "o").exists()


def test_cli_franka_needs_an_explicit_velocity_scale(tmp_path, capsys):
    rc = deploy_cli.main(["run", "--robot", "franka", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == deploy.EXIT_ERROR and "--robot franka needs --velocity-scale" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()
