"""The 20 Hz deploy loop on a robot (``run_loop``), its configuration, safety checks and
run log. The command line is ``pushjax.real.cli`` (``python -m pushjax.real``); the
simulated setup is ``pushjax.real.sim_setup``.
"""
from __future__ import annotations

import json
import math
import os
import pathlib
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from pushjax import footprint
from pushjax import task as task_lib
from pushjax.cli_args import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK  # noqa: F401 (re-exported)
from pushjax.cli_args import EXIT_USAGE as EXIT_ERROR  # bad input or a refused start: 2, as train.py / eval.py
from pushjax.config import TaskConfig
from pushjax.errors import PushjaxError, first_line


# --- clock ---------------------------------------------------------------------------------

class FixedRateClock:
    """Deadlines at ``t0 + k * period`` (monotonic; no drift from the loop's own duration).

    ``realtime=False`` makes a virtual clock: ``wait`` advances time by one period without
    sleeping (faster than real time, for simulation and tests). A tick that overruns its
    deadline is counted in ``overruns``; the next tick starts at once with the next future
    grid point as its deadline (so it may be short), and missed grid points are skipped, not
    caught up with a burst of ticks.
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

    def restart(self) -> None:
        """A new grid from now: tick 0 is now and no overruns (the start-up before the loop, e.g.
        ``move_to_start``'s waypoints, must not shift the loop's first deadline). The time
        itself runs on (a virtual clock too), so earlier timestamps stay in the past."""
        self.t0 = self.now()
        self.k = 0
        self.overruns = 0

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
            self.k += 1 + int(late // self.period)  # the grid point just passed: start at once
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
    # (the joint velocity cap is ControllerConfig.velocity_scale: the controller applies it)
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
    # Object yaws (rad) the policy's training episodes started from (its RandomizationConfig). With a
    # policy that observes the object's yaw, a start more than START_YAW_MARGIN_RAD outside them is
    # logged as a "warning" event: the policy has rarely seen that orientation. None: no check.
    trained_yaw_range_rad: tuple[float, float] | None = None
    # The object's footprint (V, 2), m, object frame about its CoM (pushjax.footprint.footprint_xy
    # of its MJCF file): needed by policies trained with observe_object_shape. None: no footprint.
    object_footprint_xy: np.ndarray | None = None
    # A per-run policy (``reset(key)``: pushjax.stall_exploration) is reset with
    # fold_in(PRNGKey(policy_seed), policy_episode).
    policy_seed: int = 0
    policy_episode: int = 0


START_YAW_MARGIN_RAD = 0.35  # ~20 deg: pushes turn the object this much within training episodes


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


FIXED_TARGET_TOLERANCE_M = 0.001  # a target this close to a fixed-target policy's own is its own


def check_target_for_policy(target_xy, task: TaskConfig, warn=None) -> None:
    """A policy trained with one fixed target (``task.randomize_target`` False) does not observe
    the target and pushes to ``task.target_xy_m`` whatever the run's target: any other target is
    a RunConfigError. A goal-conditioned policy takes any target in the workspace, but one
    outside its training targets (``target_x_range_m`` / ``target_y_range_m``) is extrapolation:
    ``warn(message)`` is called for it."""
    t = np.asarray(target_xy, dtype=np.float64).reshape(-1)
    if not task.randomize_target:
        fx, fy = task.target_xy_m
        if np.linalg.norm(t - np.array([fx, fy])) > FIXED_TARGET_TOLERANCE_M:
            raise RunConfigError(
                f"this policy was trained for the fixed target ({fx:.3f}, {fy:.3f}) m and does not observe the "
                f"target, so it would push there, not to ({t[0]:.3f}, {t[1]:.3f}): leave out the target, or use a "
                "policy trained with --randomize-target (e.g. checkpoints/contact_family_finetuned)")
        return
    (x0, x1), (y0, y1) = task.target_x_range_m, task.target_y_range_m
    if warn is not None and not (x0 <= t[0] <= x1 and y0 <= t[1] <= y1):
        warn(f"target ({t[0]:.3f}, {t[1]:.3f}) m is outside the targets this policy trained on (x [{x0:.2f}, "
             f"{x1:.2f}] m, y [{y0:.2f}, {y1:.2f}] m): untested, expect a lower success rate")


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
    if task.observe_object_shape and cfg.object_footprint_xy is None:
        raise RunConfigError("the policy observes the object's shape (observe_object_shape): give the object's "
                             "MJCF file (--object FILE) so that its footprint is known")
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
    sampled_ticks: int | None = None  # stall exploration: ticks whose action was drawn (None: not exploring)

    def summary(self) -> dict:
        def stats(v):
            return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99)), "n": len(v)} if v else None
        return {"cause": self.cause, "success": self.success, "ticks": self.ticks, "final_d2_m": self.final_d2,
                "compute_ms": stats(self.compute_ms), "perceive_ms": stats(self.perceive_ms),
                "policy_ms": stats(self.policy_ms), "ik_ms": stats(self.ik_ms), "overruns": self.overruns,
                "sampled_ticks": self.sampled_ticks}


class StopRequest(Exception):
    def __init__(self, cause: str, success: bool = False):
        super().__init__(cause)
        self.cause = cause
        self.success = success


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


def _warn_unseen_start_yaw(yaw: float, task: TaskConfig, cfg: RunConfig, log) -> None:
    # the shape descriptor turns with the object: a shape policy sees the yaw as well
    if not (task.observe_object_yaw or task.observe_object_shape) or cfg.trained_yaw_range_rad is None:
        return
    lo, hi = cfg.trained_yaw_range_rad
    if not lo - START_YAW_MARGIN_RAD <= yaw <= hi + START_YAW_MARGIN_RAD:
        log.event("warning", message=(
            f"the object starts at yaw {yaw:.2f} rad; the policy observes the yaw and its training "
            f"episodes started within [{lo:.2f}, {hi:.2f}] rad: turn the object nearer to that"))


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
        raise StopRequest(f"policy error: {first_line(exc, with_type=True)}") from None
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


def plot_run(ticks: list[dict], path: str | os.PathLike, title: str = "",
             final_d2: float | None = None) -> pathlib.Path | None:
    """d2 and the three action components against time (paper Fig. 12), PNG. Each tick logs
    d2 *before* its action; ``final_d2`` (m, the distance the loop stopped on, after the last
    action) is drawn as the last point, so the curve ends where the title's figure says."""
    if not ticks:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = np.array([r["t"] for r in ticks]) - ticks[0]["t"]
    d2 = np.array([r["d2"] for r in ticks])
    a = np.array([r["action"] for r in ticks])
    fig, ax = plt.subplots(4, 1, figsize=(6, 8), sharex=True)
    t_d2 = t
    if final_d2 is not None and len(t):
        dt = float(t[1] - t[0]) if len(t) > 1 else 0.05
        t_d2, d2 = np.append(t, t[-1] + dt), np.append(d2, final_d2)
        ax[0].plot(t_d2[-1], d2[-1], "o", color="k", label=f"final {final_d2 * 100:.1f} cm")
        ax[0].legend(loc="upper right")
    ax[0].plot(t_d2, d2, color="k")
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
    res = RunResult(cause="", success=False, ticks=0, final_d2=None,
                    sampled_ticks=0 if hasattr(policy, "sampled_steps") else None)
    last_pose, lost = None, 0
    dt = controller.config.dt
    if hasattr(policy, "reset"):  # e.g. StallExploringPolicy: its exploration noise, per run
        import jax  # noqa: PLC0415
        policy.reset(jax.random.fold_in(jax.random.PRNGKey(cfg.policy_seed), cfg.policy_episode))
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
            shape = (footprint.support(cfg.object_footprint_xy, last_pose.yaw, task.observe_object_shape, np)
                     if task.observe_object_shape else None)
            view = controller.view(q, last_pose.xy, target, last_pose.yaw, shape)
            obs = task_lib.observe(view, task, np)
            d1, d2 = float(obs[0]), float(obs[1])
            res.final_d2 = d2
            check_object_workspace(last_pose.xy, task)
            px, py = (float(v) for v in view.pusher_xy)
            m = s.workspace_margin_m
            if not (s.workspace_x_m[0] - m <= px <= s.workspace_x_m[1] + m
                    and s.workspace_y_m[0] - m <= py <= s.workspace_y_m[1] + m):
                raise StopRequest(f"end effector left the workspace at ({px:.3f}, {py:.3f}) m")
            if k == 0:
                _warn_unseen_start_yaw(last_pose.yaw, task, cfg, log)
            if frozen.update(pose, d1):
                raise StopRequest(frozen.cause)
            if d2 < radius:
                raise StopRequest(f"success (object {d2 * 100:.1f} cm from the target)", success=True)
            if k == cfg.max_ticks:
                raise StopRequest(f"time limit ({cfg.max_ticks} ticks, object {d2 * 100:.1f} cm from the target)")
            c2 = time.perf_counter()
            sampled_before = getattr(policy, "sampled_steps", None)  # stall exploration: did this tick draw?
            action = _act(policy, obs, target)
            sampled = sampled_before is not None and policy.sampled_steps > sampled_before
            if sampled_before is not None:
                res.sampled_ticks = policy.sampled_steps  # counted from the run's reset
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
                      "object_xy": [float(v) for v in last_pose.xy], "object_yaw": float(last_pose.yaw),
                      "pose_age_s": age, "lost_frames": lost,
                      "pusher_xy": [px, py], "theta": float(obs[2]), "q_cmd": q_cmd.tolist(),
                      "perceive_ms": perceive * 1e3, "policy_ms": (c3 - c2) * 1e3, "ik_ms": (c4 - c3) * 1e3,
                      "compute_ms": compute * 1e3,
                      "sampled": sampled})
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
        res.cause = f"unexpected error: {first_line(exc, with_type=True)}"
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


START_TOLERANCE_RAD = 0.01   # move_to_start: every joint this close to the start posture ends the move
START_SETTLE_TICKS = 60      # ... within this many ticks after the last waypoint (3 s at 20 Hz)


def move_to_start(robot, controller, task: TaskConfig, clock: FixedRateClock, max_ticks: int = 400,
                  settle_ticks: int = START_SETTLE_TICKS, tolerance_rad: float = START_TOLERANCE_RAD) -> None:
    """Bring the pusher to the task's start pose (``pusher_start_xy_m`` at the pusher height,
    neutral yaw) along velocity-limited joint waypoints, one per tick, then wait until the arm
    is there (a real arm's asynchronous motions lag the waypoints: the policy must not start
    mid-move). Stops the robot on error; RobotError when it does not arrive in ``settle_ticks``."""
    from pushjax.real.robot import RobotError  # noqa: PLC0415

    p, R = controller.target_pose((*task.pusher_start_xy_m, 0.0))
    try:
        q_goal = None
        for q in controller.plan_to_pose(robot.read_joints(), p, R, max_ticks=max_ticks):
            robot.command_joints(q)
            q_goal = np.asarray(q, float)
            clock.wait()
        if q_goal is None:
            return
        for _ in range(settle_ticks + 1):
            err = float(np.max(np.abs(robot.read_joints() - q_goal)))
            if err < tolerance_rad:
                return
            robot.command_joints(q_goal)
            clock.wait()
        raise RobotError(f"the arm did not reach the start pose within {settle_ticks * clock.period:.1f} s of its "
                         f"last waypoint (a joint is {err:.3f} rad off): check --velocity-scale and the robot's state")
    except BaseException:
        robot.stop()
        raise
