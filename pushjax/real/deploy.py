"""Run a pushing policy on a robot: ``python -m pushjax.deploy {calibrate,run} ...``.

The loop (paper Fig. 3), at 20 Hz on a fixed-rate clock:

    perceive (object pose, timestamped) -> observation -> policy -> mink IK -> command

The observation is built exactly as in simulation: a ``pushjax.task.TaskView`` from the
perceived object xy, the pusher pose from forward kinematics of the measured joints, and
``contact.no_contact`` (the real robot has no contact sensor), observed with
``pushjax.task.observe``. The action becomes an end-effector target with
``pushjax.task.ee_target`` (the same scaling as in simulation).

Safety: the end-effector target is clipped into a workspace box; joint velocities are capped
(controller); a pose older than ``pose_timeout_s``, a tag lost for more than
``max_lost_frames`` frames, an unreachable target, a robot or camera error, Ctrl-C, the
time limit and success (object within ``success_radius_m`` of the target) all stop the
robot, and every stop is logged with its cause.

Outputs in ``--out``: ``ticks.jsonl`` (per tick: d1, d2, action, ee target, poses, timings),
``events.jsonl`` (stops, clips), ``summary.json`` and ``fig12.png`` (d2 and the three action
components against time, as the paper's Fig. 12).

Subcommands:
  calibrate  move the robot through hand-eye stations and write a calibration JSON
  run        run the policy (``--checkpoint DIR`` or ``scripted``)
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import pathlib
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from pushjax import task as task_lib
from pushjax.config import TaskConfig

EXIT_OK, EXIT_FAILED, EXIT_ERROR = 0, 1, 2


# --- clock ---------------------------------------------------------------------------------

class FixedRateClock:
    """Deadlines at ``t0 + k * period`` (monotonic; no drift from the loop's own duration).

    ``realtime=False`` makes a virtual clock: ``wait`` advances time by one period without
    sleeping (faster than real time, for simulation and tests). A tick that overruns its
    deadline is counted in ``overruns`` and the clock skips to the next future deadline
    (it never bunches ticks together to catch up).
    """

    def __init__(self, period_s: float, realtime: bool = True, now=time.monotonic, sleep=time.sleep):
        if period_s <= 0:
            raise ValueError(f"period must be > 0, got {period_s}")
        self.period = float(period_s)
        self.realtime = realtime
        self._now, self._sleep = now, sleep
        self.t0 = now() if realtime else 0.0
        self.k = 0
        self.overruns = 0

    def now(self) -> float:
        return self._now() if self.realtime else self.t0 + self.k * self.period

    @property
    def deadline(self) -> float:
        return self.t0 + (self.k + 1) * self.period

    def wait(self) -> float:
        """Block until the next deadline; returns the slack (s, < 0 when the tick overran)."""
        if not self.realtime:
            self.k += 1
            return self.period
        slack = self.deadline - self._now()
        if slack >= 0:
            self._sleep(slack)
            self.k += 1
        else:
            self.overruns += 1
            late = -slack
            self.k += 1 + int(late // self.period)
            nxt = self.deadline - self.period
            rest = nxt - self._now()
            if rest > 0:
                self._sleep(rest)
        return slack


# --- configuration -------------------------------------------------------------------------

@dataclass(frozen=True)
class SafetyConfig:
    workspace_x_m: tuple[float, float] = (0.30, 0.70)   # end-effector target box, base frame
    workspace_y_m: tuple[float, float] = (-0.30, 0.40)
    workspace_margin_m: float = 0.05                    # measured pusher may exceed the box by this
    pose_timeout_s: float = 0.25                        # 5 ticks at 20 Hz
    max_lost_frames: int = 3                            # consecutive frames without a tag
    velocity_scale: float = 1.0                         # fraction of Franka's joint velocity limits


@dataclass(frozen=True)
class RunConfig:
    max_ticks: int = 200
    target_xy: tuple[float, float] | None = None        # default: the task's target
    success_radius_m: float | None = None               # default: the task's (2 cm)
    safety: SafetyConfig = field(default_factory=SafetyConfig)


@dataclass
class RunResult:
    cause: str
    success: bool
    ticks: int
    final_d2: float | None
    compute_ms: list = field(default_factory=list)    # per tick: perception + policy + IK
    perceive_ms: list = field(default_factory=list)
    policy_ms: list = field(default_factory=list)
    ik_ms: list = field(default_factory=list)
    overruns: int = 0

    def summary(self) -> dict:
        def stats(v):
            return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99)), "n": len(v)} if v else None
        return {"cause": self.cause, "success": self.success, "ticks": self.ticks, "final_d2_m": self.final_d2,
                "compute_ms": stats(self.compute_ms), "perceive_ms": stats(self.perceive_ms),
                "policy_ms": stats(self.policy_ms), "ik_ms": stats(self.ik_ms), "overruns": self.overruns}


class StopRequest(Exception):
    def __init__(self, cause: str, success: bool = False):
        super().__init__(cause)
        self.cause = cause
        self.success = success


# --- logging -------------------------------------------------------------------------------

class RunLog:
    """JSONL tick and event logs in ``out_dir`` (or in memory when ``out_dir`` is None)."""

    def __init__(self, out_dir: str | os.PathLike | None, echo: bool = True):
        self.out = pathlib.Path(out_dir) if out_dir else None
        self.echo = echo
        self.ticks: list[dict] = []
        self.events: list[dict] = []
        if self.out:
            self.out.mkdir(parents=True, exist_ok=True)
            self._tf = open(self.out / "ticks.jsonl", "w")
            self._ef = open(self.out / "events.jsonl", "w")

    def tick(self, row: dict) -> None:
        self.ticks.append(row)
        if self.out:
            self._tf.write(json.dumps(row) + "\n")

    def event(self, kind: str, **info) -> None:
        row = {"event": kind, **info}
        self.events.append(row)
        if self.out:
            self._ef.write(json.dumps(row) + "\n")
            self._ef.flush()
        if self.echo:
            print(f"[deploy] {kind}: " + ", ".join(f"{k}={v}" for k, v in info.items()), file=sys.stderr)

    def close(self, summary: dict | None = None) -> None:
        if self.out:
            self._tf.close()
            self._ef.close()
            if summary is not None:
                (self.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")


def plot_run(ticks: list[dict], path: str | os.PathLike, title: str = "") -> pathlib.Path | None:
    """d2 and the three action components against time (paper Fig. 12), PNG."""
    if not ticks:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = np.array([r["t"] for r in ticks]) - ticks[0]["t"]
    d2 = np.array([r["d2"] for r in ticks])
    a = np.array([r["action"] for r in ticks])
    fig, ax = plt.subplots(4, 1, figsize=(6, 8), sharex=True)
    ax[0].plot(t, d2, color="k")
    ax[0].set_ylabel("d2 (m)")
    for i, name in enumerate(("dx", "dy", "dtheta")):
        ax[i + 1].plot(t, a[:, i])
        ax[i + 1].set_ylabel(name)
        ax[i + 1].set_ylim(-1.05, 1.05)
    ax[-1].set_xlabel("time (s)")
    if title:
        ax[0].set_title(title)
    fig.tight_layout()
    path = pathlib.Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# --- the loop ------------------------------------------------------------------------------

def run_loop(robot, pose_source, controller, policy, task: TaskConfig, clock: FixedRateClock,
             cfg: RunConfig = RunConfig(), log: RunLog | None = None) -> RunResult:
    """Run until a stop condition; the robot is always stopped on return (or on raise)."""
    log = log or RunLog(None, echo=False)
    s = cfg.safety
    target = np.asarray(cfg.target_xy if cfg.target_xy is not None else task.target_xy_m, float)
    radius = cfg.success_radius_m if cfg.success_radius_m is not None else task.success_radius_m
    res = RunResult(cause="", success=False, ticks=0, final_d2=None)
    last_pose, lost = None, 0
    dt = controller.config.dt
    from pushjax.real.controller import ControllerError
    from pushjax.real.perception import PerceptionError
    from pushjax.real.robot import RobotError
    try:
        for k in range(cfg.max_ticks + 1):
            t_tick = clock.now()
            c0 = time.perf_counter()
            pose = pose_source.get()
            c1 = time.perf_counter()
            if pose is None:
                lost += 1
                if last_pose is None or lost > s.max_lost_frames:
                    raise StopRequest(f"tag lost ({lost} frame(s) without an object tag)")
            else:
                lost, last_pose = 0, pose
            age = t_tick - last_pose.timestamp
            if age > s.pose_timeout_s:
                raise StopRequest(f"stale pose ({age * 1000:.0f} ms old > {s.pose_timeout_s * 1000:.0f} ms)")
            q = robot.read_joints()
            view = controller.view(q, last_pose.xy, target)
            obs = task_lib.observe(view, task, np)
            d1, d2 = float(obs[0]), float(obs[1])
            res.final_d2 = d2
            px, py = (float(v) for v in view.pusher_xy)
            m = s.workspace_margin_m
            if not (s.workspace_x_m[0] - m <= px <= s.workspace_x_m[1] + m
                    and s.workspace_y_m[0] - m <= py <= s.workspace_y_m[1] + m):
                raise StopRequest(f"end effector left the workspace at ({px:.3f}, {py:.3f}) m")
            if d2 < radius:
                raise StopRequest(f"success (object {d2 * 100:.1f} cm from the target)", success=True)
            if k == cfg.max_ticks:
                raise StopRequest(f"time limit ({cfg.max_ticks} ticks, object {d2 * 100:.1f} cm from the target)")
            c2 = time.perf_counter()
            action = np.clip(np.asarray(policy.act(obs, target), np.float64).reshape(-1), -1.0, 1.0)
            if action.shape != (3,) or not np.all(np.isfinite(action)):
                raise StopRequest(f"policy returned an invalid action {action}")
            c3 = time.perf_counter()
            ee = task_lib.ee_target(view, action, task, np)
            ee_safe = ee.copy()
            ee_safe[0] = min(max(ee[0], s.workspace_x_m[0]), s.workspace_x_m[1])
            ee_safe[1] = min(max(ee[1], s.workspace_y_m[0]), s.workspace_y_m[1])
            clipped = bool(np.any(ee_safe != ee))
            if clipped:
                log.event("workspace_clip", tick=k, target=[round(float(v), 4) for v in ee[:2]],
                          clipped_to=[round(float(v), 4) for v in ee_safe[:2]])
            try:
                q_cmd = controller.step_to_pose(q, *controller.target_pose(ee_safe))
            except ControllerError as exc:
                raise StopRequest(f"unreachable target: {exc}") from None
            q_cmd = q + np.clip(q_cmd - q, -controller.v_max * dt, controller.v_max * dt)  # belt and braces
            c4 = time.perf_counter()
            robot.command_joints(q_cmd)
            perceive = getattr(pose_source, "last_compute_s", None)
            perceive = (c1 - c0) if perceive is None else perceive
            compute = perceive + (c3 - c2) + (c4 - c3)
            res.compute_ms.append(compute * 1e3)
            res.perceive_ms.append(perceive * 1e3)
            res.policy_ms.append((c3 - c2) * 1e3)
            res.ik_ms.append((c4 - c3) * 1e3)
            log.tick({"tick": k, "t": t_tick, "d1": d1, "d2": d2, "action": action.tolist(),
                      "ee_target": [float(v) for v in ee_safe], "clipped": clipped,
                      "object_xy": [float(v) for v in last_pose.xy], "pose_age_s": age, "lost_frames": lost,
                      "pusher_xy": [px, py], "theta": float(obs[2]), "q_cmd": q_cmd.tolist(),
                      "perceive_ms": perceive * 1e3, "policy_ms": (c3 - c2) * 1e3, "ik_ms": (c4 - c3) * 1e3,
                      "compute_ms": compute * 1e3})
            res.ticks = k + 1
            clock.wait()
    except StopRequest as stop:
        res.cause, res.success = stop.cause, stop.success
    except KeyboardInterrupt:
        res.cause = "interrupted (Ctrl-C)"
    except RobotError as exc:
        res.cause = f"robot error: {exc}"
    except PerceptionError as exc:
        res.cause = f"perception error: {exc}"
    finally:
        try:
            robot.stop()
        except Exception as exc:  # noqa: BLE001 - report, never mask the original cause
            log.event("stop_failed", error=str(exc))
        if not res.cause:
            res.cause = "aborted by an unexpected error"
        res.overruns = clock.overruns
        log.event("stop", cause=res.cause, success=res.success, ticks=res.ticks,
                  final_d2_m=None if res.final_d2 is None else round(res.final_d2, 4))
    return res


def move_to_start(robot, controller, task: TaskConfig, clock: FixedRateClock, max_ticks: int = 400) -> None:
    """Bring the pusher to the task's start pose (``pusher_start_xy_m`` at the pusher height,
    neutral yaw) along velocity-limited joint waypoints, one per tick; stops the robot on error."""
    p, R = controller.target_pose((*task.pusher_start_xy_m, 0.0))
    try:
        for q in controller.plan_to_pose(robot.read_joints(), p, R, max_ticks=max_ticks):
            robot.command_joints(q)
            clock.wait()
    except BaseException:
        robot.stop()
        raise


# --- simulated setup -------------------------------------------------------------------------

@dataclass
class SimSetup:
    tagged: object
    robot: object
    controller: object
    camera: object | None = None

    def close(self):
        if self.camera is not None:
            self.camera.close()
            self.camera = None
        self.robot.close()


def make_sim_setup(object_name: str = "block", task: TaskConfig = TaskConfig(), *, latency_ticks: int = 0,
                   joint_noise_std: float = 0.0, seed: int = 0, camera: bool = True, velocity_scale: float = 1.0,
                   clock=None) -> SimSetup:
    """SimFranka in the tagged scene, the mink controller and (optionally) the rendered camera."""
    from pushjax.config import EnvConfig
    from pushjax.real.controller import CartesianController, ControllerConfig
    from pushjax.real.pose_source import SimCamera
    from pushjax.real.robot import SimFranka
    from pushjax.real.sim_scene import build_tagged_scene
    tagged = build_tagged_scene(object_name)
    robot = SimFranka(tagged.scene, EnvConfig(object_name=object_name, task=task), latency_ticks=latency_ticks,
                      joint_noise_std=joint_noise_std, seed=seed)
    ctrl = CartesianController(None, task, ControllerConfig(dt=task.control_dt, velocity_scale=velocity_scale),
                               q_home=robot.core.q_home)
    cam = None
    if camera:
        cam = SimCamera(robot.model, robot.data, tagged.camera, tagged.intrinsics,
                        clock or (lambda: robot.time))
    return SimSetup(tagged, robot, ctrl, cam)


def calibrate_sim(setup: SimSetup, n_poses: int = 12, seed: int = 0, settle_ticks: int = 8,
                  center=(0.55, 0.0, 0.07), radius_m: float = 0.06, max_tilt_rad: float = 0.35,
                  nominal_yaw: float = -0.6, log=print):
    """Hand-eye calibration in the simulated scene: the hand tag viewed by the camera at
    ``suggest_calibration_poses`` stations reached with mink; returns HandEyeCalibration.

    Uses only measured joints (FK) and camera images; the camera's true pose is not read."""
    from pushjax.real.controller import ControllerError, down_rotation_np
    from pushjax.real.handeye import CalibrationError, CalibrationRecorder, suggest_calibration_poses
    from pushjax.real.perception import AprilTagDetector
    robot, ctrl, cam = setup.robot, setup.controller, setup.camera
    tag = setup.tagged.hand_tag
    det = AprilTagDetector(tag.size_m, tag_id=tag.tag_id)
    # Nominal hand yaw: the hand tag (on the hand's +x face) turned toward the camera. Only
    # a rough direction is needed (the camera's azimuth as set up), not its pose.
    poses = suggest_calibration_poses(n_poses, center, radius_m, max_tilt_rad, seed=seed,
                                      R_nominal=down_rotation_np(nominal_yaw))
    rec = CalibrationRecorder()
    for i, T in enumerate(poses):
        try:
            path = ctrl.plan_to_pose(robot.read_joints(), T[:3, 3], T[:3, :3], max_ticks=200)
        except ControllerError as exc:
            log(f"station {i}: skipped ({exc})")
            continue
        for q in path:
            robot.command_joints(q)
        for _ in range(settle_ticks):
            robot.command_joints(path[-1])
        img, _ = cam.read()
        d = det.detect(img, cam.intrinsics)
        if d is None:
            log(f"station {i}: hand tag not visible, skipped")
            continue
        rec.add(ctrl.T_base_ee(robot.read_joints()), d.T_cam_tag)
    if len(rec) < 3:
        raise CalibrationError(f"only {len(rec)} stations saw the hand tag; need >= 3")
    return rec.calibrate()


# --- CLI -----------------------------------------------------------------------------------

class CliError(Exception):
    pass


def _task_and_policy(checkpoint: str):
    from pushjax.policy import load_policy
    if checkpoint == "scripted":
        task = TaskConfig()
        return task, load_policy("scripted", task)
    from pushjax.training import checkpoint as ckpt
    c = ckpt.load(checkpoint)
    task = c.config.env.task
    return task, load_policy(checkpoint, task)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m pushjax.deploy", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def robot_args(sp):
        sp.add_argument("--robot", choices=("sim", "franka"), default="sim")
        sp.add_argument("--ip", default="172.16.0.2", help="Franka FCI IP (--robot franka)")
        sp.add_argument("--object", default="block", help="sim: object name or MJCF file")
        sp.add_argument("--seed", type=int, default=0)
        sp.add_argument("--latency-ticks", type=int, default=0, help="sim: command latency")
        sp.add_argument("--joint-noise", type=float, default=0.0, help="sim: joint reading noise std, rad")
        sp.add_argument("--velocity-scale", type=float, default=1.0, help="joint velocity cap, fraction of Franka's")
        sp.add_argument("--camera", default="0", help="franka: cv2.VideoCapture index or URL")
        sp.add_argument("--intrinsics", help="franka: camera intrinsics JSON")

    c = sub.add_parser("calibrate", help="hand-eye calibration (eye-to-hand, tag on the hand)")
    robot_args(c)
    c.add_argument("--poses", type=int, default=12)
    c.add_argument("--out", required=True, help="calibration JSON to write")

    r = sub.add_parser("run", help="run a policy")
    robot_args(r)
    r.add_argument("--checkpoint", default="scripted", help="checkpoint directory, or 'scripted'")
    r.add_argument("--calibration", help="calibration JSON (from 'calibrate')")
    r.add_argument("--perception", choices=("camera", "truth"), default="camera",
                   help="sim: object poses from rendered images (camera) or ground truth")
    r.add_argument("--object-tags", help="franka: JSON list of object tags (see pose_source.load_object_tags)")
    r.add_argument("--out", default="runs/deploy", help="output directory (logs, plot)")
    r.add_argument("--max-ticks", type=int, default=200)
    r.add_argument("--target", type=float, nargs=2, metavar=("X", "Y"))
    r.add_argument("--pose-timeout", type=float, default=0.25, help="s")
    r.add_argument("--max-lost-frames", type=int, default=3)
    r.add_argument("--fast", action="store_true", help="sim: run faster than real time")
    r.add_argument("--episode", type=int, default=0, help="sim: episode draw (randomization key)")
    return p


def _calibrate(args) -> int:
    from pushjax.real.transforms import rotation_angle_deg
    if args.robot == "franka":
        raise CliError("calibrate --robot franka is not implemented: record pairs with "
                       "pushjax.real.handeye.record_pairs and your camera, then calibrate_eye_to_hand")
    setup = make_sim_setup(args.object, latency_ticks=args.latency_ticks, joint_noise_std=args.joint_noise,
                           seed=args.seed, velocity_scale=args.velocity_scale)
    try:
        calib = calibrate_sim(setup, n_poses=args.poses, seed=args.seed, log=lambda m: print(m, file=sys.stderr))
        calib.save(args.out)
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


def _run(args) -> int:
    from pushjax.real.handeye import HandEyeCalibration
    from pushjax.real.pose_source import CameraPoseSource, GroundTruthPoseSource, TagPoseEstimator, sim_object_tags
    task, policy = _task_and_policy(args.checkpoint)
    safety = SafetyConfig(workspace_x_m=task.ee_x_range_m, workspace_y_m=task.ee_y_range_m,
                          pose_timeout_s=args.pose_timeout, max_lost_frames=args.max_lost_frames,
                          velocity_scale=args.velocity_scale)
    cfg = RunConfig(max_ticks=args.max_ticks, target_xy=tuple(args.target) if args.target else None, safety=safety)
    calib = None
    if args.perception == "camera" or args.robot == "franka":
        if not args.calibration:
            raise CliError("--calibration FILE is required (make one with 'calibrate')")
        calib = HandEyeCalibration.load(args.calibration)
    if args.robot == "sim":
        import jax
        clock = FixedRateClock(task.control_dt, realtime=not args.fast)
        setup = make_sim_setup(args.object, task, latency_ticks=args.latency_ticks, joint_noise_std=args.joint_noise,
                               seed=args.seed, camera=args.perception == "camera", velocity_scale=args.velocity_scale,
                               clock=clock.now)
        setup.robot.reset_episode(jax.random.PRNGKey(args.episode))
        if cfg.target_xy is None:
            cfg = dataclasses.replace(cfg, target_xy=tuple(float(v) for v in setup.robot.params.target_xy))
        robot, ctrl = setup.robot, setup.controller
        if args.perception == "camera":
            est = TagPoseEstimator(calib.T_base_cam, setup.camera.intrinsics, sim_object_tags(setup.tagged),
                                   refine_edges=False)
            source = CameraPoseSource(setup.camera, est)
        else:
            source = GroundTruthPoseSource(robot, clock.now)
        closer = setup.close
    else:
        from pushjax.real.controller import CartesianController, ControllerConfig
        from pushjax.real.pose_source import OpenCVCamera, load_intrinsics, load_object_tags
        from pushjax.real.robot import FrankaRobot
        if not args.intrinsics or not args.object_tags:
            raise CliError("--robot franka needs --intrinsics FILE and --object-tags FILE")
        intr = load_intrinsics(args.intrinsics)
        tags = load_object_tags(args.object_tags)
        clock = FixedRateClock(task.control_dt, realtime=True)
        cam = OpenCVCamera(int(args.camera) if args.camera.isdigit() else args.camera, intr, clock.now)
        try:
            robot = FrankaRobot(args.ip)
        except BaseException:
            cam.close()
            raise
        ctrl = CartesianController(None, task, ControllerConfig(dt=task.control_dt, velocity_scale=args.velocity_scale))
        source = CameraPoseSource(cam, TagPoseEstimator(calib.T_base_cam, intr, tags, refine_edges=False))
        try:
            move_to_start(robot, ctrl, task, clock)
        except BaseException:
            cam.close()
            robot.close()
            raise

        def closer():
            cam.close()
            robot.close()
    log = RunLog(args.out)
    try:
        clock.t0 = clock.now() if clock.realtime else 0.0
        res = run_loop(robot, source, ctrl, policy, task, clock, cfg, log)
    finally:
        closer()
    summary = {**res.summary(), "checkpoint": args.checkpoint, "robot": args.robot, "object": args.object,
               "perception": args.perception, "target_xy": list(cfg.target_xy) if cfg.target_xy else list(task.target_xy_m)}
    log.close(summary)
    plot_run(log.ticks, pathlib.Path(args.out) / "fig12.png", title=f"{args.object}: {res.cause}")
    c = summary["compute_ms"]
    print(f"{res.cause}; {res.ticks} ticks" + (f"; compute median {c['median']:.2f} ms, p99 {c['p99']:.2f} ms" if c else "")
          + f"; logs in {args.out}")
    return EXIT_OK if res.success else EXIT_FAILED


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from pushjax.real.controller import ControllerError
    from pushjax.real.handeye import CalibrationError
    from pushjax.real.perception import PerceptionError
    from pushjax.real.robot import RobotError
    from pushjax.scene import ObjectFileError
    from pushjax.training.checkpoint import CheckpointError
    try:
        return _calibrate(args) if args.command == "calibrate" else _run(args)
    except (CliError, CalibrationError, CheckpointError, ControllerError, PerceptionError, RobotError,
            ObjectFileError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("error: interrupted (Ctrl-C)", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
