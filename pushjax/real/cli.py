"""Run a pushing policy on a robot: ``python -m pushjax.real {calibrate,run} ...``.

The loop (paper Fig. 3), at 20 Hz on a fixed-rate clock:

    perceive (object pose, timestamped) -> observation -> policy -> mink IK -> command

The observation is built exactly as in simulation: a ``pushjax.task.TaskView`` from the
perceived object xy, the pusher pose from forward kinematics of the measured joints, and
``contact.no_contact`` (the real robot has no contact sensor), observed with
``pushjax.task.observe``. The action becomes an end-effector target with
``pushjax.task.ee_target`` (the same scaling as in simulation).

Safety: the end-effector target is clipped into a workspace box; joint velocities are capped
(controller). These stop the robot, each logged as a ``stop`` event with its cause:
a pose older than ``pose_timeout_s``; a tag lost for more than ``max_lost_frames`` frames;
a frozen pose (below); the object outside the object workspace
(``TaskConfig.object_x_range_m`` / ``object_y_range_m``, the simulation's failure
termination); the measured pusher outside the end-effector box plus a margin; a measured or
commanded joint within ``joint_limit_margin_rad`` of its limit (limits: the arm model's
``jnt_range``); an unreachable target; a policy exception or invalid action; a robot or
camera error; Ctrl-C; the time limit; and success (object within ``success_radius_m`` of
the target). A target outside the object workspace (less the success radius) is refused
before the robot moves (``RunConfigError``).

Frozen pose: a pose source that keeps returning one pose with fresh timestamps (a stuck
camera driver or tracker) passes the staleness check. It is caught as the perceived object
pose (xy and yaw) exactly equal (``==``, bit for bit) to the previous tick's pose on
``frozen_pose_ticks`` = N = 10 consecutive ticks (0.5 s at 20 Hz) while the pusher is within
contact range of the perceived object (d1 <= ``frozen_contact_d1_m`` = 6 cm: the block's half
diagonal 4.7 cm plus the pusher's half width 1.4 cm) and the previous tick commanded the
pusher to move (>= ``frozen_min_step_m`` = 2 mm in xy). A real camera's estimate is never
bit-identical from frame to frame; simulated ground truth is, for a resting object, so only
ticks where the pusher is pushing or about to push count. Measured on the simulated ground
truth (scripted, contact and baseline policies; block, triangle, circle and hexagon; 36
episodes): the longest such run was 1 tick (3 ticks with a 10 cm contact range); on the
rendered camera (block, contact and scripted policies, 7 episodes), whose estimate of a
resting object repeated exactly on up to 98 ticks in a row, also 1 tick.

Outputs in ``--out``: ``ticks.jsonl`` (per tick: d1, d2, action, ee target, poses, timings),
``events.jsonl`` (stops, clips), ``summary.json`` and ``fig12.png`` (d2 and the three action
components against time, as the paper's Fig. 12).

Subcommands:
  calibrate  move the robot through hand-eye stations and write a calibration JSON (it also
             records the camera's intrinsics, which ``run`` compares with the camera in use)
  run        run the policy (``--checkpoint DIR`` or ``scripted``)

``--robot-xml PATH`` (both): the robot MJCF the controller uses (default ``mjcf/panda.xml``),
checked against Franka's published kinematics first (``pushjax.real.robot_model``).

Exit codes: 0 success; 1 the run stopped without success (time limit or a safety stop,
``summary.json`` says which); 2 bad input or an error (one line on stderr; ``summary.json``
is written whenever the output directory had been opened); 130 interrupted (Ctrl-C).
``run`` refuses an ``--out`` that already holds a run's ``summary.json`` unless ``--overwrite``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import sys
from dataclasses import dataclass
from typing import Callable

import numpy as np

from pushjax.cli_args import (Parser, UsageError, add_checkpoint, add_out, add_seed, finite_nonneg_float, nonneg_int,
                              positive_float, positive_int, resolve_checkpoint, seed_int, unit_fraction,
                              writable_file)
from pushjax.config import BUILTIN_OBJECTS, StallExplorationConfig, TaskConfig
from pushjax.errors import PushjaxError, first_line
from pushjax.real.tags import TAG_THICKNESS_M as TARGET_TAG_THICKNESS_M
from pushjax.real.tags import SIM_TAG_IDS, TARGET_TAG_ID, TARGET_TAG_SIZE_M

from pushjax.real.deploy import (EXIT_ERROR, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, JOINT_LIMIT_MARGIN_RAD, FixedRateClock, RunConfig,
                                 RunConfigError, RunLog, RunResult, SafetyConfig, move_to_start, plot_run,
                                 check_target_for_policy, run_loop, validate_run_config, validate_target)
from pushjax.real.sim_setup import calibrate_sim, make_sim_setup


# --- CLI -----------------------------------------------------------------------------------

CALIBRATION_CAMERA_KEY = "camera_intrinsics"   # added by 'calibrate' to the calibration JSON
INTRINSICS_REL_TOL = 1e-3                       # fx, fy: relative tolerance
PRINCIPAL_POINT_TOL_PX = 1.0                    # cx, cy
DIST_TOL = 1e-3                                 # distortion coefficients, absolute


_STALL = StallExplorationConfig()  # run --explore-when-stalled's settings
DESCRIPTION = "Run a pushing policy on a robot (simulated or a real Franka) through mink IK, or calibrate its camera."
EXITS = ("exit codes: 0 success; 1 the run stopped without success (time limit or a safety stop,\n"
         "summary.json says which); 2 bad input or an error (one line on stderr); 130 interrupted (Ctrl-C)")
RUN_EXAMPLES = """examples:
  python -m pushjax.real run --robot sim --perception truth --fast                    # scripted pusher, true poses
  python -m pushjax.real run --robot sim --checkpoint checkpoints/contact --calibration runs/calib.json
  python -m pushjax.real run --robot sim --checkpoint checkpoints/contact_family_finetuned \\
      --calibration runs/calib.json --object mjcf/objects/eval_set/eval04_T.xml --target 0.52 -0.08
  python -m pushjax.real run --robot franka --checkpoint checkpoints/contact --calibration calib.json \\
      --intrinsics camera.json --object-tags tags.json --velocity-scale 0.3

"""
EPILOG = ("subcommands: calibrate (hand-eye calibration) and run (a policy);\n"
          "python -m pushjax.real run --help for the run's options and examples.\n\n" + EXITS)


class CliError(PushjaxError):
    pass


def _warn(message: str) -> None:
    print(f"warning: {message}", file=sys.stderr)


def _check_target(xy, task: TaskConfig, checkpoint: str) -> None:
    """A target (m, base frame) inside the workspace and, for a learned policy, one it was trained
    for (a fixed-target policy refuses others; a goal-conditioned one warns outside its training
    targets). The scripted pusher reads any target."""
    validate_target(xy, task)
    if checkpoint != "scripted":
        check_target_for_policy(xy, task, warn=_warn)


def _task_and_policy(checkpoint: str):
    """(task, policy, the object yaws its training episodes started from (rad) or None)."""
    from pushjax.policy import load_policy
    if checkpoint == "scripted":
        task = TaskConfig()
        return task, load_policy("scripted", task), None
    from pushjax.training import checkpoint as ckpt
    checkpoint = resolve_checkpoint(checkpoint)  # a training run directory: its best/ (else final/, last/)
    c = ckpt.load(checkpoint)
    task = c.config.env.task.for_evaluation()  # success at the task's radius, a training margin or not
    return task, load_policy(checkpoint, task), tuple(c.config.env.randomization.object_yaw_range_rad)


def _parser() -> argparse.ArgumentParser:
    raw = argparse.RawDescriptionHelpFormatter
    p = Parser(prog="python -m pushjax.real", description=DESCRIPTION, epilog=EPILOG, formatter_class=raw)
    sub = p.add_subparsers(dest="command", required=True)

    def robot_args(sp):
        sp.add_argument("--robot", choices=("sim", "franka"), default="sim",
                        help="sim: the simulated Panda, camera and table (default); franka: a real Panda over FCI")
        sp.add_argument("--ip", default="172.16.0.2", help="Franka FCI IP (--robot franka)")
        sp.add_argument("--robot-xml", metavar="PATH",
                        help="robot MJCF for the controller and joint limits (default mjcf/panda.xml); "
                             "checked against Franka's kinematics")
        sp.add_argument("--object", metavar="NAME|FILE",
                        help=f"sim: the object on the table, a built-in name ({', '.join(BUILTIN_OBJECTS)}) or an "
                             "object .xml (default block); franka: the object's .xml, required by policies that "
                             "observe its shape (--observe-object-shape)")
        add_seed(sp, what="sim: object pose, physics and sensor noise; run --explore-when-stalled: its noise")
        sp.add_argument("--latency-ticks", type=nonneg_int, default=0,
                        help="sim: command latency, control ticks (default 0)")
        sp.add_argument("--joint-noise", type=finite_nonneg_float, default=0.0,
                        help="sim: joint reading noise std, rad (default 0)")
        sp.add_argument("--velocity-scale", type=unit_fraction, default=None,
                        help="joint velocity cap and franky dynamics factor, fraction of Franka's, in (0, 1]: 1 is "
                             "what the policy was trained with, lower moves less far per tick than it asks "
                             "(sim default 1; required with --robot franka: start low, e.g. 0.3, on a new setup)")
        sp.add_argument("--camera", default="0", help="franka: cv2.VideoCapture index or URL (default 0)")
        sp.add_argument("--intrinsics", help="franka: camera intrinsics JSON")

    c = sub.add_parser("calibrate", help="hand-eye calibration (eye-to-hand, tag on the hand)", formatter_class=raw,
                       description="Move the hand through calibration stations, detect the tag on it in the camera\n"
                                   "image and solve Tsai's eye-to-hand calibration; writes T_base_cam and the camera's\n"
                                   "intrinsics to --out (simulated robot only: on a real one record pairs with\n"
                                   "pushjax.real.handeye.record_pairs).",
                       epilog="example:\n  python -m pushjax.real calibrate --robot sim --out runs/calib.json\n\n" + EXITS)
    robot_args(c)
    c.add_argument("--poses", type=positive_int, default=12, help="calibration poses of the hand (default 12)")
    add_out(c, what="calibration JSON to write", required=True)
    c.add_argument("--overwrite", action="store_true", help="replace the calibration already in --out")

    r = sub.add_parser("run", help="run a policy", formatter_class=raw,
                       description="The 20 Hz loop: object pose (camera or ground truth) -> observation -> policy ->\n"
                                   "mink IK -> joint targets; every unsafe state stops the robot. Logs, summary.json\n"
                                   "and fig12.png go to --out.",
                       epilog=RUN_EXAMPLES + EXITS)
    robot_args(r)
    add_checkpoint(r, default="scripted", scripted=True)
    r.add_argument("--calibration", help="calibration JSON (from 'calibrate')")
    r.add_argument("--perception", choices=("camera", "truth"), default="camera",
                   help="sim: object poses from rendered images (camera, the default; needs --calibration) or ground truth")
    r.add_argument("--object-tags", help="franka: JSON list of object tags (see pose_source.load_object_tags)")
    add_out(r, what="output directory (logs, plot; default runs/deploy)", default=pathlib.Path("runs/deploy"))
    r.add_argument("--overwrite", action="store_true", help="replace the run already in --out")
    r.add_argument("--max-ticks", type=positive_int, default=200, help="stop after this many 20 Hz ticks (default 200 = 10 s)")
    r.add_argument("--target", type=float, nargs=2, metavar=("X", "Y"),
                   help="target of the object's centre, m, robot base frame (default: the checkpoint's task "
                        "target); checked against the workspace")
    r.add_argument("--target-tag", type=int, metavar="ID",
                   help="read the target from an AprilTag 36h11 with this id lying flat on the table (its centre); "
                        f"sim: a tag is laid at --target (else the episode's target); e.g. {TARGET_TAG_ID}")
    r.add_argument("--target-tag-size", type=positive_float, default=TARGET_TAG_SIZE_M, metavar="M",
                   help=f"black-square edge of the target tag, m (default {TARGET_TAG_SIZE_M})")
    r.add_argument("--pose-timeout", type=positive_float, default=0.25,
                   help="stop when no object pose arrived for this long, s (default 0.25)")
    r.add_argument("--max-lost-frames", type=nonneg_int, default=3,
                   help="stop after this many frames in a row without the object's tag (default 3)")
    r.add_argument("--joint-limit-margin", type=finite_nonneg_float, default=JOINT_LIMIT_MARGIN_RAD,
                   help=f"rad: stop when a joint comes this close to its limit (default {JOINT_LIMIT_MARGIN_RAD})")
    r.add_argument("--explore-when-stalled", action="store_true",
                   help="a learned policy: sample its own distribution instead of its mode while the object has "
                        f"been still and the pusher has not closed on it for {_STALL.steps} ticks "
                        f"(< {_STALL.move_m * 1000:g} mm), or neither has closed in by {_STALL.progress_m * 100:g} cm "
                        f"over {_STALL.progress_steps} ticks (slow progress), short of the target "
                        "(StallExplorationConfig; the noise is drawn from --seed and --episode)")
    r.add_argument("--fast", action="store_true", help="sim: run faster than real time")
    r.add_argument("--episode", type=seed_int, default=0, help="sim: episode draw (randomization key)")
    return p


def _robot_xml(args) -> pathlib.Path | None:
    """The ``--robot-xml`` path (None: the default ``mjcf/panda.xml``), after checking it against
    Franka's kinematics (RobotModelError, one line)."""
    from pushjax.real.robot_model import load_robot_model
    path = pathlib.Path(args.robot_xml) if args.robot_xml else None
    load_robot_model(path)
    return path


# -- calibration files and the camera ---------------------------------------------------------

def _intrinsics_dict(intr) -> dict:
    """A ``CameraIntrinsics`` as JSON: focal lengths and principal point in px, image size in px,
    OpenCV distortion coefficients."""
    return {"fx": float(intr.fx), "fy": float(intr.fy), "cx": float(intr.cx), "cy": float(intr.cy),
            "width": int(intr.width), "height": int(intr.height), "dist": [float(d) for d in intr.dist]}


def _describe(d: dict) -> str:
    return f"{d['width']}x{d['height']} px, fx {d['fx']:.1f}, fy {d['fy']:.1f}, cx {d['cx']:.1f}, cy {d['cy']:.1f}"


def record_calibration_camera(path: str | os.PathLike, intr) -> None:
    """Add the camera's intrinsics (``CALIBRATION_CAMERA_KEY``) to a calibration JSON written by
    ``HandEyeCalibration.save`` (which ignores extra keys on load), so that ``run`` can refuse
    the calibration with another camera."""
    path = pathlib.Path(path)
    data = json.loads(path.read_text())
    data[CALIBRATION_CAMERA_KEY] = _intrinsics_dict(intr)
    path.write_text(json.dumps(data, indent=2) + "\n")


def _same_camera(rec: dict, cur: dict) -> bool:
    """Recorded intrinsics ``rec`` match the current ``cur`` (both ``_intrinsics_dict``) within tolerance."""
    if int(rec["width"]) != cur["width"] or int(rec["height"]) != cur["height"]:
        return False
    for k in ("fx", "fy"):
        if abs(float(rec[k]) - cur[k]) > INTRINSICS_REL_TOL * cur[k]:
            return False
    if max(abs(float(rec["cx"]) - cur["cx"]), abs(float(rec["cy"]) - cur["cy"])) > PRINCIPAL_POINT_TOL_PX:
        return False
    dist, cur_dist = [float(v) for v in rec.get("dist", cur["dist"])], cur["dist"]
    n = max(len(dist), len(cur_dist))
    return all(abs(a - b) <= DIST_TOL for a, b in zip(_pad(dist, n), _pad(cur_dist, n)))


def _pad(coeffs: list, n: int) -> list:
    """Distortion coefficients padded with zeros to ``n`` (missing coefficients are zero)."""
    return list(coeffs) + [0.0] * (n - len(coeffs))


def check_calibration_camera(path: str | os.PathLike, intr) -> bool:
    """Refuse (CliError, one line) a calibration made with another camera: the intrinsics it
    records (``calibrate`` writes them) must match ``intr`` (image size exactly, focal lengths
    within 0.1 %, principal point within 1 px, distortion within 1e-3). Returns False (after a
    one-line warning) when the file records no camera, so nothing could be checked."""
    try:
        rec = json.loads(pathlib.Path(path).read_text()).get(CALIBRATION_CAMERA_KEY)
    except (OSError, ValueError, AttributeError) as exc:
        raise CliError(f"cannot read calibration file {path}: {exc}") from None
    if rec is None:
        print(f"warning: calibration file {path} does not record its camera's intrinsics; cannot check it was made "
              "with this camera (recalibrate with 'calibrate' to record them)", file=sys.stderr)
        return False
    cur = _intrinsics_dict(intr)
    try:
        same = _same_camera(rec, cur)
    except (KeyError, TypeError, ValueError) as exc:
        raise CliError(f"calibration file {path}: malformed {CALIBRATION_CAMERA_KEY} ({exc!r})") from None
    if not same:
        raise CliError(f"calibration file {path} was made with another camera ({_describe(rec)}), not the camera in "
                       f"use ({_describe(cur)}): calibrate this camera with 'python -m pushjax.real calibrate'")
    return True


# -- calibrate ------------------------------------------------------------------------------

def _open_log(out: pathlib.Path) -> RunLog:
    """The run's log directory, or a one-line CliError (a file there, no permission, ...)."""
    if pathlib.Path(out).exists() and not pathlib.Path(out).is_dir():
        raise CliError(f"--out {out} is a file, not a directory: choose another --out")
    try:
        return RunLog(out)
    except OSError as exc:
        raise CliError(f"cannot write the run's logs in {out}: {exc.strerror or exc}; choose another --out") from None


def _calibrate(args) -> int:
    from pushjax.real.transforms import rotation_angle_deg
    robot_xml = _robot_xml(args)
    if args.robot == "franka":
        raise CliError("calibrate --robot franka is not implemented: record pairs with "
                       "pushjax.real.handeye.record_pairs and your camera, then calibrate_eye_to_hand")
    writable_file(args.out, "--out", args.overwrite)  # before calibrating, whose result it would lose
    setup = make_sim_setup(args.object, latency_ticks=args.latency_ticks, joint_noise_std=args.joint_noise,
                           seed=args.seed, velocity_scale=args.velocity_scale, robot_xml=robot_xml)
    try:
        calib = calibrate_sim(setup, n_poses=args.poses, seed=args.seed, log=lambda m: print(m, file=sys.stderr))
        calib.save(args.out)
        record_calibration_camera(args.out, setup.camera.intrinsics)
        from pushjax.real.sim_scene import true_T_base_cam
        T = true_T_base_cam(setup.robot.model, setup.robot.data)
        err_mm = 1000 * float(np.linalg.norm(calib.T_base_cam[:3, 3] - T[:3, 3]))
        print(f"calibration: {calib.n_pairs} pairs, residual {calib.residual_mm:.2f} mm / {calib.residual_deg:.3f} deg; "
              f"wrote {args.out}")
        print(f"(simulation only) error vs the true camera pose: {err_mm:.2f} mm, "
              f"{rotation_angle_deg(calib.T_base_cam, T):.3f} deg")
    finally:
        setup.close()
    return EXIT_OK


# -- run ------------------------------------------------------------------------------------

@dataclass
class _Session:
    """What a run drives: the robot, the pose source, the controller and the clock."""
    robot: object
    source: object
    controller: object
    clock: FixedRateClock
    close: Callable[[], None]     # release camera and robot
    target_xy: tuple[float, float] | None = None   # the episode's target (sim), or the target tag's
    target_from_tag: bool = False                  # target_xy was read from the target tag
    target_tag_error_m: float | None = None        # sim: |target tag estimate - true target|, m


def _open_sim(args, task: TaskConfig, calib, robot_xml) -> _Session:
    """Simulated robot, ground-truth or rendered-camera poses, reset to episode ``--episode``."""
    import jax
    from pushjax.real.pose_source import CameraPoseSource, GroundTruthPoseSource, TagPoseEstimator, sim_object_tags
    clock = FixedRateClock(task.control_dt, realtime=not args.fast)
    setup = make_sim_setup(args.object, task, latency_ticks=args.latency_ticks, joint_noise_std=args.joint_noise,
                           seed=args.seed, camera=args.perception == "camera", velocity_scale=args.velocity_scale,
                           clock=clock.now, robot_xml=robot_xml, target_tag_id=args.target_tag,
                           target_tag_size_m=args.target_tag_size)
    try:
        robot = setup.robot
        if args.perception == "camera":
            check_calibration_camera(args.calibration, setup.camera.intrinsics)
            est = TagPoseEstimator(calib.T_base_cam, setup.camera.intrinsics, sim_object_tags(setup.tagged),
                                   refine_edges=False)
            source = CameraPoseSource(setup.camera, est)
        else:
            source = GroundTruthPoseSource(robot, clock.now)
        robot.reset_episode(jax.random.PRNGKey(args.episode))
        target = tuple(float(v) for v in (args.target if args.target is not None else robot.params.target_xy))
        if args.target_tag is None:
            return _Session(robot, source, setup.controller, clock, setup.close, target)
        # The tag lies at the true target (--target, else the episode's); the loop uses what the
        # camera makes of it, as on the real robot.
        from pushjax.real.sim_scene import place_target_tag
        place_target_tag(robot.model, robot.data, target)
        seen = _locate_target(setup.camera, calib, args, task, setup.tagged.target_tag.T_mount_tag[2, 3])
    except BaseException:
        setup.close()
        raise
    return _Session(robot, source, setup.controller, clock, setup.close, seen, True,
                    float(np.linalg.norm(np.asarray(seen) - np.asarray(target))))


def _locate_target(camera, calib, args, task: TaskConfig, tag_thickness_m: float) -> tuple[float, float]:
    """The target read from the tag on the table (``--target-tag``), checked against the workspace."""
    from pushjax.real.pose_source import locate_target_tag
    xy = locate_target_tag(camera, calib.T_base_cam, args.target_tag, args.target_tag_size,
                           tag_thickness_m=tag_thickness_m)
    _check_target(xy, task, args.checkpoint)
    print(f"target from tag {args.target_tag}: ({xy[0]:.3f}, {xy[1]:.3f}) m", file=sys.stderr)
    return float(xy[0]), float(xy[1])


def _load_franka_inputs(args, calib):
    """(intrinsics, object tags) for --robot franka, checked before anything is opened."""
    from pushjax.real.pose_source import load_intrinsics, load_object_tags
    if not args.intrinsics or not args.object_tags:
        raise CliError("--robot franka needs --intrinsics FILE and --object-tags FILE")
    intr = load_intrinsics(args.intrinsics)
    check_calibration_camera(args.calibration, intr)
    tags = load_object_tags(args.object_tags)
    if args.target_tag is not None and args.target_tag in {t.tag_id for t in tags}:
        raise CliError(f"--target-tag {args.target_tag} is also an object tag in {args.object_tags}: "
                       "print the target tag with another id")
    return intr, tags


def _open_franka(args, task: TaskConfig, calib, robot_xml, intr, tags) -> _Session:
    """Camera, then the Franka, then the controller; the pusher is brought to its start pose."""
    from pushjax.real.controller import CartesianController, ControllerConfig
    from pushjax.real.pose_source import CameraPoseSource, OpenCVCamera, TagPoseEstimator
    from pushjax.real.robot import FrankaRobot
    clock = FixedRateClock(task.control_dt, realtime=True)
    cam = OpenCVCamera(int(args.camera) if args.camera.isdigit() else args.camera, intr, clock.now)
    robot = None
    try:
        robot = FrankaRobot(args.ip, relative_dynamics_factor=args.velocity_scale)
        ctrl = CartesianController(None if robot_xml is None else str(robot_xml), task,
                                   ControllerConfig(dt=task.control_dt, velocity_scale=args.velocity_scale))
        source = CameraPoseSource(cam, TagPoseEstimator(calib.T_base_cam, intr, tags, refine_edges=False))
        target = None
        if args.target_tag is not None:  # before the arm moves: it may cover the tag at the start pose
            target = _locate_target(cam, calib, args, task, TARGET_TAG_THICKNESS_M)
        move_to_start(robot, ctrl, task, clock)
    except BaseException:
        cam.close()
        if robot is not None:
            robot.close()
        raise

    def close():
        cam.close()
        robot.close()
    return _Session(robot, source, ctrl, clock, close, target, target is not None)


def _summary(res: RunResult | None, error: BaseException | None, args, target_xy, session=None) -> dict:
    """summary.json: the run's result, or the error that ended it before or during the loop."""
    if res is None:
        cause = "interrupted (Ctrl-C)" if isinstance(error, KeyboardInterrupt) else \
            f"error: {first_line(error, with_type=True) if error is not None else 'no result'}"
        res = RunResult(cause=cause, success=False, ticks=0, final_d2=None)
    return {**res.summary(), "checkpoint": args.checkpoint, "robot": args.robot, "object": args.object,
            "perception": args.perception, "robot_xml": args.robot_xml,
            "target_xy": None if target_xy is None else [float(v) for v in target_xy],
            "target_source": ("tag" if session is not None and session.target_from_tag else
                              "--target" if args.target is not None else "task"),
            "target_tag_error_m": None if session is None else session.target_tag_error_m,
            "explore_when_stalled": bool(getattr(args, "explore_when_stalled", False)),
            # its triggers (StallExplorationConfig: the slow-progress one since 2026-12-18); None without it
            "stall_exploration": dataclasses.asdict(_STALL) if getattr(args, "explore_when_stalled", False) else None,
            "seed": args.seed}


def _finish(log: RunLog, res: RunResult | None, error: BaseException | None, args, target_xy, session=None) -> None:
    """Write summary.json and the plot; never raises over the run's own error."""
    log.close(_summary(res, error, args, target_xy, session))
    try:
        title = f"{args.object}: {res.cause if res else 'error'}"
        plot_run(log.ticks, pathlib.Path(args.out) / "fig12.png", title=title,
                 final_d2=res.final_d2 if res else None)
    except Exception as exc:  # noqa: BLE001 - the plot is a convenience
        print(f"warning: could not write the plot: {first_line(exc, with_type=True)}", file=sys.stderr)


@dataclass
class _RunInputs:
    """Everything ``run`` checks before it opens the log, the camera or the robot."""
    task: TaskConfig
    policy: object
    robot_xml: pathlib.Path | None
    cfg: RunConfig
    calib: object | None                # HandEyeCalibration (camera perception or --robot franka)
    franka_inputs: tuple | None         # (intrinsics, object tags) for --robot franka


def _check_run_inputs(args) -> _RunInputs:
    """Load and check the policy, target, robot model, run settings and calibration; every
    failure is a one-line error raised before anything is opened or moved."""
    from pushjax.real.handeye import HandEyeCalibration
    task, policy, trained_yaws = _task_and_policy(args.checkpoint)
    if args.explore_when_stalled:
        if args.checkpoint == "scripted":
            raise CliError("--explore-when-stalled samples a learned policy's distribution; the scripted pusher has "
                           "none (give --checkpoint DIR)")
        from pushjax.stall_exploration import StallExploringPolicy
        policy = StallExploringPolicy(policy, _STALL, task)
    if args.target is not None:
        _check_target(args.target, task, args.checkpoint)
    if args.target_tag is not None and args.checkpoint != "scripted" and not task.randomize_target:
        raise CliError("--target-tag moves the target, but this policy was trained for one fixed target "
                       f"({task.target_xy_m[0]:.3f}, {task.target_xy_m[1]:.3f}) m and does not observe it: use a "
                       "policy trained with --randomize-target (e.g. checkpoints/contact_family_finetuned)")
    if args.target_tag is not None:
        if args.robot == "franka" and args.target is not None:
            raise CliError("give --target X Y or --target-tag ID, not both (the tag is the target on the robot)")
        if args.robot == "sim" and args.perception != "camera":
            raise CliError("--target-tag needs --perception camera (the tag is read from the camera image)")
        if args.robot == "sim" and args.target_tag in SIM_TAG_IDS:
            raise CliError(f"--target-tag {args.target_tag} is taken in the simulated scene (tags "
                           f"{', '.join(map(str, SIM_TAG_IDS))} are on the object and hand): use e.g. {TARGET_TAG_ID}")
        if args.target_tag < 0 or not args.target_tag_size > 0:
            raise CliError(f"--target-tag takes a tag id >= 0 and --target-tag-size > 0 m, got "
                           f"{args.target_tag} and {args.target_tag_size}")
    robot_xml = _robot_xml(args)
    if args.robot == "sim":  # a bad object file fails here, before the log is opened
        from pushjax.scene import build_scene
        build_scene(args.object)
    safety = SafetyConfig(workspace_x_m=task.ee_x_range_m, workspace_y_m=task.ee_y_range_m,
                          pose_timeout_s=args.pose_timeout, max_lost_frames=args.max_lost_frames,
                          joint_limit_margin_rad=args.joint_limit_margin)
    cfg = RunConfig(max_ticks=args.max_ticks, target_xy=tuple(args.target) if args.target else None, safety=safety,
                    trained_yaw_range_rad=trained_yaws, object_footprint_xy=_object_footprint(args.object, task),
                    policy_seed=args.seed, policy_episode=args.episode)
    validate_run_config(cfg, task)
    calib = None
    if args.perception == "camera" or args.robot == "franka":
        if not args.calibration:
            raise CliError("--calibration FILE is required (make one with 'calibrate')")
        calib = HandEyeCalibration.load(args.calibration)
    franka_inputs = _load_franka_inputs(args, calib) if args.robot == "franka" else None
    if (pathlib.Path(args.out) / "summary.json").exists() and not args.overwrite:  # the last check
        raise CliError(f"{args.out} already holds a run (summary.json); pass --overwrite or another --out")
    return _RunInputs(task, policy, robot_xml, cfg, calib, franka_inputs)


def _object_footprint(obj: str | None, task: TaskConfig):
    """The footprint of ``--object`` (a built-in name or an MJCF file) when the policy observes
    the object's shape, else None (ObjectFileError, one line, for a bad file; CliError without
    ``--object`` on the robot, where no default object can be assumed)."""
    if not task.observe_object_shape:
        return None
    if obj is None:
        raise CliError("this policy observes the object's shape (observe_object_shape): give the object's MJCF "
                       "with --object FILE (its footprint about the centre of mass)")
    from pushjax.scene import build_scene
    fp = build_scene(obj).ids.footprint_xy
    print(f"shape descriptor: the footprint of {obj} ({len(fp)} corners)", file=sys.stderr)
    return fp


def _run(args) -> int:
    """``run``: checks, then log, session and loop; summary.json is written whatever happens
    once the log is open (the exception, if any, still propagates to ``main``)."""
    inp = _check_run_inputs(args)
    task, cfg = inp.task, inp.cfg
    log = _open_log(args.out)
    res, error, session = None, None, None
    try:
        if args.robot == "sim":
            session = _open_sim(args, task, inp.calib, inp.robot_xml)
        else:
            session = _open_franka(args, task, inp.calib, inp.robot_xml, *inp.franka_inputs)
        if session.target_from_tag or (cfg.target_xy is None and session.target_xy is not None):
            cfg = dataclasses.replace(cfg, target_xy=session.target_xy)
        clock = session.clock
        clock.restart()
        res = run_loop(session.robot, session.source, session.controller, inp.policy, task, clock, cfg, log)
    except BaseException as exc:
        error = exc
        raise
    finally:
        try:
            if session is not None:
                session.close()
        finally:
            _finish(log, res, error, args, cfg.target_xy if cfg.target_xy is not None else task.target_xy_m, session)
    c = res.summary()["compute_ms"]
    print(f"{res.cause}; {res.ticks} ticks" + (f"; compute median {c['median']:.2f} ms, p99 {c['p99']:.2f} ms" if c else "")
          + f"; logs in {args.out}")
    return EXIT_OK if res.success else EXIT_FAILED


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.object is None and args.robot == "sim":
        args.object = "block"
    if args.velocity_scale is None:
        if args.robot == "franka" and args.command == "run":
            print("error: --robot franka needs --velocity-scale S in (0, 1]: 1 moves as the policy was trained, "
                  "lower is slower than it asks; start low (e.g. 0.3) on a new setup", file=sys.stderr)
            return EXIT_ERROR
        args.velocity_scale = 1.0
    from pushjax.real.controller import ControllerError
    from pushjax.real.handeye import CalibrationError
    from pushjax.real.perception import PerceptionError
    from pushjax.real.robot import RobotError
    from pushjax.real.robot_model import RobotModelError
    from pushjax.scene import ObjectFileError
    from pushjax.training.checkpoint import CheckpointError
    try:
        return _calibrate(args) if args.command == "calibrate" else _run(args)
    except (CliError, UsageError, CalibrationError, CheckpointError, ControllerError, PerceptionError, RobotError,
            RobotModelError, RunConfigError, ObjectFileError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("interrupted (Ctrl-C)", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
