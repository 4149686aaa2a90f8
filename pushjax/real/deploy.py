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
is written whenever the output directory had been opened).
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
from typing import Callable

import numpy as np

from pushjax import task as task_lib
from pushjax.config import TaskConfig
from pushjax.errors import PushjaxError, first_line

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

JOINT_LIMIT_MARGIN_RAD = 0.05      # stop this close to a joint limit (measured or commanded)
FROZEN_POSE_TICKS = 10             # N: repeats of one exact pose that mean a frozen source (0.5 s at 20 Hz)
FROZEN_CONTACT_D1_M = 0.06         # "in contact range": pusher within this of the object centre
FROZEN_MIN_STEP_M = 0.002          # "commanded to move": previous tick's pusher step at least this


@dataclass(frozen=True)
class SafetyConfig:
    workspace_x_m: tuple[float, float] = (0.30, 0.70)   # end-effector target box, base frame
    workspace_y_m: tuple[float, float] = (-0.30, 0.40)
    workspace_margin_m: float = 0.05                    # measured pusher may exceed the box by this
    pose_timeout_s: float = 0.25                        # 5 ticks at 20 Hz
    max_lost_frames: int = 3                            # consecutive frames without a tag
    velocity_scale: float = 1.0                         # fraction of Franka's joint velocity limits
    joint_limit_margin_rad: float = JOINT_LIMIT_MARGIN_RAD
    frozen_pose_ticks: int = FROZEN_POSE_TICKS
    frozen_contact_d1_m: float = FROZEN_CONTACT_D1_M
    frozen_min_step_m: float = FROZEN_MIN_STEP_M


@dataclass(frozen=True)
class RunConfig:
    max_ticks: int = 200
    target_xy: tuple[float, float] | None = None        # default: the task's target
    success_radius_m: float | None = None               # default: the task's (2 cm)
    safety: SafetyConfig = field(default_factory=SafetyConfig)


class RunConfigError(PushjaxError, ValueError):
    """A run setting is unsafe or invalid; raised before the robot moves (one-line message)."""


def _check_box(name: str, box) -> None:
    lo, hi = (float(v) for v in box)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise RunConfigError(f"{name} must be (low, high) with low < high, got {tuple(box)}")


def validate_target(target_xy, task: TaskConfig, success_radius_m: float | None = None) -> np.ndarray:
    """The target (2,) m if it lies inside the object workspace (``task.object_x_range_m`` /
    ``object_y_range_m``) shrunk by the success radius (so that every success position is inside
    it); else RunConfigError saying where the workspace is."""
    r = task.success_radius_m if success_radius_m is None else float(success_radius_m)
    t = np.asarray(target_xy, dtype=np.float64).reshape(-1)
    if t.shape != (2,) or not np.all(np.isfinite(t)):
        raise RunConfigError(f"target must be 2 finite numbers (x, y) in m, got {target_xy}")
    (x0, x1), (y0, y1) = task.object_x_range_m, task.object_y_range_m
    if not (x0 + r <= t[0] <= x1 - r and y0 + r <= t[1] <= y1 - r):
        raise RunConfigError(
            f"target ({t[0]:.3f}, {t[1]:.3f}) m is outside the object workspace x [{x0:.2f}, {x1:.2f}] m, "
            f"y [{y0:.2f}, {y1:.2f}] m (less the {r * 100:.1f} cm success radius): choose a target inside it")
    return t


def validate_run_config(cfg: RunConfig, task: TaskConfig) -> tuple[np.ndarray, float]:
    """(target xy (2,) m, success radius m) of a valid run; RunConfigError otherwise."""
    s = cfg.safety
    radius = cfg.success_radius_m if cfg.success_radius_m is not None else task.success_radius_m
    if not radius > 0:
        raise RunConfigError(f"success radius must be > 0 m, got {radius}")
    if int(cfg.max_ticks) != cfg.max_ticks or cfg.max_ticks < 0:
        raise RunConfigError(f"max_ticks must be an integer >= 0, got {cfg.max_ticks}")
    _check_box("end-effector workspace x", s.workspace_x_m)
    _check_box("end-effector workspace y", s.workspace_y_m)
    _check_box("object workspace x", task.object_x_range_m)
    _check_box("object workspace y", task.object_y_range_m)
    for name in ("workspace_margin_m", "joint_limit_margin_rad", "frozen_contact_d1_m", "frozen_min_step_m"):
        if not getattr(s, name) >= 0:
            raise RunConfigError(f"safety.{name} must be >= 0, got {getattr(s, name)}")
    if not s.pose_timeout_s > 0:
        raise RunConfigError(f"pose timeout must be > 0 s, got {s.pose_timeout_s}")
    if s.max_lost_frames < 0 or s.frozen_pose_ticks < 1:
        raise RunConfigError(f"max_lost_frames must be >= 0 and frozen_pose_ticks >= 1, got "
                             f"{s.max_lost_frames} and {s.frozen_pose_ticks}")
    target = validate_target(cfg.target_xy if cfg.target_xy is not None else task.target_xy_m, task, radius)
    return target, float(radius)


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


def one_line(exc: BaseException) -> str:
    """``Type: first line of the message`` (the exception's last traceback line, without the traceback)."""
    return first_line(exc, with_type=True)


# --- safety checks -------------------------------------------------------------------------

def arm_joint_limits(controller) -> tuple[np.ndarray, np.ndarray]:
    """(lower (7,), upper (7,)) joint limits, rad: the controller's arm model ``jnt_range``
    (joints joint1..joint7); Franka's published limits if the controller has no model."""
    from pushjax.real import robot_model
    model = getattr(controller, "model", None)
    if model is None:
        return np.array(robot_model.FRANKA_Q_LOWER), np.array(robot_model.FRANKA_Q_UPPER)
    return robot_model.joint_limits(model)


def check_joint_margin(q, q_lower, q_upper, margin_rad: float, what: str) -> None:
    """StopRequest if any joint of ``q`` (7,) rad is within ``margin_rad`` of its limit."""
    q = np.asarray(q, dtype=np.float64).reshape(-1)
    close = (q < np.asarray(q_lower) + margin_rad) | (q > np.asarray(q_upper) - margin_rad)
    if np.any(close):
        i = int(np.argmax(close))
        raise StopRequest(f"joint limit: {what} joint{i + 1} at {q[i]:.3f} rad is within {margin_rad:.3f} rad of its "
                          f"limits [{q_lower[i]:.4f}, {q_upper[i]:.4f}] rad")


def check_object_workspace(object_xy, task: TaskConfig) -> None:
    """StopRequest if the perceived object xy (m) is outside the object workspace."""
    x, y = (float(v) for v in object_xy)
    (x0, x1), (y0, y1) = task.object_x_range_m, task.object_y_range_m
    if not task_lib.in_object_workspace((x, y), task):
        raise StopRequest(f"object left the workspace at ({x:.3f}, {y:.3f}) m (object workspace x [{x0:.2f}, "
                          f"{x1:.2f}] m, y [{y0:.2f}, {y1:.2f}] m)")


class FrozenPoseDetector:
    """Detects a pose source stuck on one pose while its timestamps stay fresh.

    A tick counts when the fresh pose (xy and yaw) is exactly equal to the previous fresh pose,
    the pusher is within ``contact_d1_m`` of the perceived object (d1, m) and the previous tick
    commanded a pusher step of at least ``min_step_m`` (m, xy). ``n_ticks`` counting ticks in a
    row trip it; any other tick (or a lost frame) resets the count.
    """

    def __init__(self, n_ticks: int = FROZEN_POSE_TICKS, contact_d1_m: float = FROZEN_CONTACT_D1_M,
                 min_step_m: float = FROZEN_MIN_STEP_M):
        self.n_ticks, self.contact_d1_m, self.min_step_m = int(n_ticks), float(contact_d1_m), float(min_step_m)
        self.count = 0
        self._prev: tuple | None = None
        self._step_m = 0.0

    def update(self, pose, d1_m: float) -> bool:
        """Feed this tick's pose (None: lost frame) and d1 (m); True when the pose is frozen."""
        if pose is None:
            self.count = 0
            return False
        key = (*(float(v) for v in np.asarray(pose.xy).reshape(-1)), float(pose.yaw))
        same = key == self._prev
        self._prev = key
        counts = same and d1_m <= self.contact_d1_m and self._step_m >= self.min_step_m
        self.count = self.count + 1 if counts else 0
        return self.count >= self.n_ticks

    def commanded(self, step_m: float) -> None:
        """The pusher step (m, xy) commanded this tick (checked on the next ``update``)."""
        self._step_m = float(step_m)

    @property
    def cause(self) -> str:
        return (f"frozen pose: the object pose repeated exactly on {self.count} ticks while the pusher moved within "
                f"{self.contact_d1_m * 100:.0f} cm of it (camera or tracker stuck?)")


def _act(policy, obs, target) -> np.ndarray:
    """The policy's action (3,) clipped to [-1, 1]; a policy exception or invalid action -> StopRequest."""
    try:
        action = np.clip(np.asarray(policy.act(obs, target), np.float64).reshape(-1), -1.0, 1.0)
    except Exception as exc:  # noqa: BLE001 - any policy failure stops the robot, cleanly
        raise StopRequest(f"policy error: {one_line(exc)}") from None
    if action.shape != (3,) or not np.all(np.isfinite(action)):
        raise StopRequest(f"policy returned an invalid action {action}")
    return action


# --- logging -------------------------------------------------------------------------------

class RunLog:
    """JSONL tick and event logs in ``out_dir`` (or in memory when ``out_dir`` is None)."""

    def __init__(self, out_dir: str | os.PathLike | None, echo: bool = True):
        self.out = pathlib.Path(out_dir) if out_dir else None
        self.echo = echo
        self.ticks: list[dict] = []
        self.events: list[dict] = []
        self.closed = False
        if self.out:
            self.out.mkdir(parents=True, exist_ok=True)
            self._tf = open(self.out / "ticks.jsonl", "w")
            self._ef = open(self.out / "events.jsonl", "w")

    def tick(self, row: dict) -> None:
        self.ticks.append(row)
        if self.out:
            self._tf.write(json.dumps(row) + "\n")

    def event(self, kind: str, *, echo: bool | None = None, **info) -> None:
        """Record an event; ``echo=False`` keeps it off stderr (e.g. a traceback)."""
        row = {"event": kind, **info}
        self.events.append(row)
        if self.out:
            self._ef.write(json.dumps(row) + "\n")
            self._ef.flush()
        if self.echo if echo is None else echo:
            print(f"[deploy] {kind}: " + ", ".join(f"{k}={v}" for k, v in info.items()), file=sys.stderr)

    def close(self, summary: dict | None = None) -> None:
        if self.out and not self.closed:
            self._tf.close()
            self._ef.close()
            if summary is not None:
                (self.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        self.closed = True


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
             cfg: RunConfig | None = None, log: RunLog | None = None) -> RunResult:
    """Run until a stop condition; the robot is always stopped on return (or on raise).

    Raises RunConfigError (logged as a ``rejected`` event) before touching the robot when
    ``cfg`` is invalid, e.g. a target outside the object workspace. Every other failure,
    including a policy exception or an unexpected error, ends the run with its cause in
    ``RunResult.cause`` and a ``stop`` event (an unexpected error's traceback goes to the
    event log only)."""
    cfg = RunConfig() if cfg is None else cfg
    log = log or RunLog(None, echo=False)
    try:
        target, radius = validate_run_config(cfg, task)
    except RunConfigError as exc:
        log.event("rejected", error=str(exc))
        raise
    s = cfg.safety
    q_lower, q_upper = arm_joint_limits(controller)
    frozen = FrozenPoseDetector(s.frozen_pose_ticks, s.frozen_contact_d1_m, s.frozen_min_step_m)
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
            check_joint_margin(q, q_lower, q_upper, s.joint_limit_margin_rad, "measured")
            view = controller.view(q, last_pose.xy, target)
            obs = task_lib.observe(view, task, np)
            d1, d2 = float(obs[0]), float(obs[1])
            res.final_d2 = d2
            check_object_workspace(last_pose.xy, task)
            px, py = (float(v) for v in view.pusher_xy)
            m = s.workspace_margin_m
            if not (s.workspace_x_m[0] - m <= px <= s.workspace_x_m[1] + m
                    and s.workspace_y_m[0] - m <= py <= s.workspace_y_m[1] + m):
                raise StopRequest(f"end effector left the workspace at ({px:.3f}, {py:.3f}) m")
            if frozen.update(pose, d1):
                raise StopRequest(frozen.cause)
            if d2 < radius:
                raise StopRequest(f"success (object {d2 * 100:.1f} cm from the target)", success=True)
            if k == cfg.max_ticks:
                raise StopRequest(f"time limit ({cfg.max_ticks} ticks, object {d2 * 100:.1f} cm from the target)")
            c2 = time.perf_counter()
            action = _act(policy, obs, target)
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
            check_joint_margin(q_cmd, q_lower, q_upper, s.joint_limit_margin_rad, "commanded")
            c4 = time.perf_counter()
            robot.command_joints(q_cmd)
            frozen.commanded(math.hypot(ee_safe[0] - px, ee_safe[1] - py))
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
    except Exception as exc:  # noqa: BLE001 - stop cleanly; the traceback goes to the event log
        import traceback
        res.cause = f"unexpected error: {one_line(exc)}"
        log.event("error", echo=False, traceback=traceback.format_exc())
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
                   clock=None, robot_xml: str | os.PathLike | None = None) -> SimSetup:
    """SimFranka in the tagged scene, the mink controller and (optionally) the rendered camera.

    ``robot_xml``: the robot MJCF the controller uses (None: ``mjcf/panda.xml``); the simulated
    robot itself is always the scene's Panda. Validate it first (``robot_model.load_robot_model``)."""
    from pushjax.config import EnvConfig
    from pushjax.real.controller import CartesianController, ControllerConfig
    from pushjax.real.pose_source import SimCamera
    from pushjax.real.robot import SimFranka
    from pushjax.real.sim_scene import build_tagged_scene
    tagged = build_tagged_scene(object_name)
    robot = SimFranka(tagged.scene, EnvConfig(object_name=object_name, task=task), latency_ticks=latency_ticks,
                      joint_noise_std=joint_noise_std, seed=seed)
    try:
        ctrl = CartesianController(None if robot_xml is None else str(robot_xml), task,
                                   ControllerConfig(dt=task.control_dt, velocity_scale=velocity_scale),
                                   q_home=robot.core.q_home)
        cam = None
        if camera:
            cam = SimCamera(robot.model, robot.data, tagged.camera, tagged.intrinsics,
                            clock or (lambda: robot.time))
    except BaseException:
        robot.close()
        raise
    return SimSetup(tagged, robot, ctrl, cam)


def calibrate_sim(setup: SimSetup, n_poses: int = 12, seed: int = 0, settle_ticks: int = 8,
                  center=(0.55, 0.0, 0.07), radius_m: float = 0.06, max_tilt_rad: float = 0.35,
                  nominal_yaw: float = -0.6, log=print):
    """Hand-eye calibration in the simulated scene: the hand tag viewed by the camera at
    ``suggest_calibration_poses`` stations reached with mink; returns HandEyeCalibration.

    Uses only measured joints (FK) and camera images; the camera's true pose is not read."""
    from pushjax.geometry import down_rotation
    from pushjax.real.controller import ControllerError
    from pushjax.real.handeye import CalibrationError, CalibrationRecorder, suggest_calibration_poses
    from pushjax.real.perception import AprilTagDetector
    robot, ctrl, cam = setup.robot, setup.controller, setup.camera
    tag = setup.tagged.hand_tag
    det = AprilTagDetector(tag.size_m, tag_id=tag.tag_id)
    # Nominal hand yaw: the hand tag (on the hand's +x face) turned toward the camera. Only
    # a rough direction is needed (the camera's azimuth as set up), not its pose.
    poses = suggest_calibration_poses(n_poses, center, radius_m, max_tilt_rad, seed=seed,
                                      R_nominal=down_rotation(nominal_yaw, np))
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

CALIBRATION_CAMERA_KEY = "camera_intrinsics"   # added by 'calibrate' to the calibration JSON
INTRINSICS_REL_TOL = 1e-3                       # fx, fy: relative tolerance
PRINCIPAL_POINT_TOL_PX = 1.0                    # cx, cy
DIST_TOL = 1e-3                                 # distortion coefficients, absolute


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
    p = argparse.ArgumentParser(prog="python -m pushjax.real", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def robot_args(sp):
        sp.add_argument("--robot", choices=("sim", "franka"), default="sim")
        sp.add_argument("--ip", default="172.16.0.2", help="Franka FCI IP (--robot franka)")
        sp.add_argument("--robot-xml", metavar="PATH",
                        help="robot MJCF for the controller and joint limits (default mjcf/panda.xml); "
                             "checked against Franka's kinematics")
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
    r.add_argument("--joint-limit-margin", type=float, default=JOINT_LIMIT_MARGIN_RAD,
                   help="rad: stop when a joint comes this close to its limit")
    r.add_argument("--fast", action="store_true", help="sim: run faster than real time")
    r.add_argument("--episode", type=int, default=0, help="sim: episode draw (randomization key)")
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

def _calibrate(args) -> int:
    from pushjax.real.transforms import rotation_angle_deg
    robot_xml = _robot_xml(args)
    if args.robot == "franka":
        raise CliError("calibrate --robot franka is not implemented: record pairs with "
                       "pushjax.real.handeye.record_pairs and your camera, then calibrate_eye_to_hand")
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
    target_xy: tuple[float, float] | None = None   # the episode's target (sim)


def _open_sim(args, task: TaskConfig, calib, robot_xml) -> _Session:
    """Simulated robot, ground-truth or rendered-camera poses, reset to episode ``--episode``."""
    import jax
    from pushjax.real.pose_source import CameraPoseSource, GroundTruthPoseSource, TagPoseEstimator, sim_object_tags
    clock = FixedRateClock(task.control_dt, realtime=not args.fast)
    setup = make_sim_setup(args.object, task, latency_ticks=args.latency_ticks, joint_noise_std=args.joint_noise,
                           seed=args.seed, camera=args.perception == "camera", velocity_scale=args.velocity_scale,
                           clock=clock.now, robot_xml=robot_xml)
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
        target = tuple(float(v) for v in robot.params.target_xy)
    except BaseException:
        setup.close()
        raise
    return _Session(robot, source, setup.controller, clock, setup.close, target)


def _load_franka_inputs(args, calib):
    """(intrinsics, object tags) for --robot franka, checked before anything is opened."""
    from pushjax.real.pose_source import load_intrinsics, load_object_tags
    if not args.intrinsics or not args.object_tags:
        raise CliError("--robot franka needs --intrinsics FILE and --object-tags FILE")
    intr = load_intrinsics(args.intrinsics)
    check_calibration_camera(args.calibration, intr)
    return intr, load_object_tags(args.object_tags)


def _open_franka(args, task: TaskConfig, calib, robot_xml, intr, tags) -> _Session:
    """Camera, then the Franka, then the controller; the pusher is brought to its start pose."""
    from pushjax.real.controller import CartesianController, ControllerConfig
    from pushjax.real.pose_source import CameraPoseSource, OpenCVCamera, TagPoseEstimator
    from pushjax.real.robot import FrankaRobot
    clock = FixedRateClock(task.control_dt, realtime=True)
    cam = OpenCVCamera(int(args.camera) if args.camera.isdigit() else args.camera, intr, clock.now)
    robot = None
    try:
        robot = FrankaRobot(args.ip)
        ctrl = CartesianController(None if robot_xml is None else str(robot_xml), task,
                                   ControllerConfig(dt=task.control_dt, velocity_scale=args.velocity_scale))
        source = CameraPoseSource(cam, TagPoseEstimator(calib.T_base_cam, intr, tags, refine_edges=False))
        move_to_start(robot, ctrl, task, clock)
    except BaseException:
        cam.close()
        if robot is not None:
            robot.close()
        raise

    def close():
        cam.close()
        robot.close()
    return _Session(robot, source, ctrl, clock, close)


def _summary(res: RunResult | None, error: BaseException | None, args, target_xy) -> dict:
    """summary.json: the run's result, or the error that ended it before or during the loop."""
    if res is None:
        cause = "interrupted (Ctrl-C)" if isinstance(error, KeyboardInterrupt) else \
            f"error: {one_line(error) if error is not None else 'no result'}"
        res = RunResult(cause=cause, success=False, ticks=0, final_d2=None)
    return {**res.summary(), "checkpoint": args.checkpoint, "robot": args.robot, "object": args.object,
            "perception": args.perception, "robot_xml": args.robot_xml,
            "target_xy": None if target_xy is None else [float(v) for v in target_xy]}


def _finish(log: RunLog, res: RunResult | None, error: BaseException | None, args, target_xy) -> None:
    """Write summary.json and the plot; never raises over the run's own error."""
    log.close(_summary(res, error, args, target_xy))
    try:
        title = f"{args.object}: {res.cause if res else 'error'}"
        plot_run(log.ticks, pathlib.Path(args.out) / "fig12.png", title=title)
    except Exception as exc:  # noqa: BLE001 - the plot is a convenience
        print(f"warning: could not write the plot: {one_line(exc)}", file=sys.stderr)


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
    task, policy = _task_and_policy(args.checkpoint)
    if args.target is not None:
        validate_target(args.target, task)
    robot_xml = _robot_xml(args)
    safety = SafetyConfig(workspace_x_m=task.ee_x_range_m, workspace_y_m=task.ee_y_range_m,
                          pose_timeout_s=args.pose_timeout, max_lost_frames=args.max_lost_frames,
                          velocity_scale=args.velocity_scale, joint_limit_margin_rad=args.joint_limit_margin)
    cfg = RunConfig(max_ticks=args.max_ticks, target_xy=tuple(args.target) if args.target else None, safety=safety)
    validate_run_config(cfg, task)
    calib = None
    if args.perception == "camera" or args.robot == "franka":
        if not args.calibration:
            raise CliError("--calibration FILE is required (make one with 'calibrate')")
        calib = HandEyeCalibration.load(args.calibration)
    franka_inputs = _load_franka_inputs(args, calib) if args.robot == "franka" else None
    return _RunInputs(task, policy, robot_xml, cfg, calib, franka_inputs)


def _run(args) -> int:
    """``run``: checks, then log, session and loop; summary.json is written whatever happens
    once the log is open (the exception, if any, still propagates to ``main``)."""
    inp = _check_run_inputs(args)
    task, cfg = inp.task, inp.cfg
    log = RunLog(args.out)
    res, error, session = None, None, None
    try:
        if args.robot == "sim":
            session = _open_sim(args, task, inp.calib, inp.robot_xml)
        else:
            session = _open_franka(args, task, inp.calib, inp.robot_xml, *inp.franka_inputs)
        if cfg.target_xy is None and session.target_xy is not None:
            cfg = dataclasses.replace(cfg, target_xy=session.target_xy)
        clock = session.clock
        clock.t0 = clock.now() if clock.realtime else 0.0
        res = run_loop(session.robot, session.source, session.controller, inp.policy, task, clock, cfg, log)
    except BaseException as exc:
        error = exc
        raise
    finally:
        try:
            if session is not None:
                session.close()
        finally:
            _finish(log, res, error, args, cfg.target_xy if cfg.target_xy is not None else task.target_xy_m)
    c = res.summary()["compute_ms"]
    print(f"{res.cause}; {res.ticks} ticks" + (f"; compute median {c['median']:.2f} ms, p99 {c['p99']:.2f} ms" if c else "")
          + f"; logs in {args.out}")
    return EXIT_OK if res.success else EXIT_FAILED


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from pushjax.real.controller import ControllerError
    from pushjax.real.handeye import CalibrationError
    from pushjax.real.perception import PerceptionError
    from pushjax.real.robot import RobotError
    from pushjax.real.robot_model import RobotModelError
    from pushjax.scene import ObjectFileError
    from pushjax.training.checkpoint import CheckpointError
    try:
        return _calibrate(args) if args.command == "calibrate" else _run(args)
    except (CliError, CalibrationError, CheckpointError, ControllerError, PerceptionError, RobotError,
            RobotModelError, RunConfigError, ObjectFileError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("error: interrupted (Ctrl-C)", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
