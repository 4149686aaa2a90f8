"""Real-robot controller (pushjax.real.controller): per-call IK time and false "unreachable" reports.

  python bench/bench_controller.py                       # 200 targets per scenario, seed 0
  python bench/bench_controller.py --targets 500 --seed 1 --json out.json

Targets: workspace x 0.35-0.65 m, y -0.25-0.35 m, the task's pusher height, yaw in
{0, +-0.75, +-1.5} rad from the neutral yaw (``controller.target_pose((x, y, theta))``); each
target is a large jump from the last. Scenarios, each one ``step_to_pose`` call timed per tick:

* ``jumps``: from the ready pose, every target in turn, one tick each (the arm lags far behind).
* ``chase``: from the ready pose, every target in turn, tracked for up to ``--ticks`` ticks or
  until reached, so the arm wanders the workspace through the postures mink's step leads it to.
* ``random_starts``: one tick from a random reachable posture (the posture-regularized IK of a
  random pose at 2-25 cm height) toward a random target.

A target counts as reachable when ``solve`` from the ready pose reaches it within the
controller's reach tolerance; a ControllerError on such a target is a false "unreachable".
Also: ``plan_to_pose`` from the ready pose to the task's start pose (ticks, per-joint travel, time).
Per call: wall time and this thread's CPU time (the same unless other processes hold the
cores). Requirement (issue): no false "unreachable"; per call p99 <= 5 ms and max <= 10 ms.
"""
from __future__ import annotations

import argparse
import gc
import json
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from pushjax.config import TaskConfig  # noqa: E402
from pushjax.real.controller import READY_Q, CartesianController, ControllerError  # noqa: E402

YAWS_RAD = (0.0, 0.75, -0.75, 1.5, -1.5)     # relative to the neutral yaw
X_RANGE_M, Y_RANGE_M = (0.35, 0.65), (-0.25, 0.35)
START_HEIGHT_RANGE_M = (0.02, 0.25)          # random starts' pusher height


def draw_targets(ctrl: CartesianController, n: int, rng) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` target poses (position (3,) m, rotation (3, 3)) over the workspace."""
    return [ctrl.target_pose((rng.uniform(*X_RANGE_M), rng.uniform(*Y_RANGE_M), rng.choice(YAWS_RAD)))
            for _ in range(n)]


def reachable_from_ready(ctrl: CartesianController, p, R) -> bool:
    e_p, e_r = ctrl.pose_error(*ctrl.fk(ctrl.solve(READY_Q, p, R)), p, R)
    return e_p <= ctrl.config.reach_tolerance_m and e_r <= ctrl.config.reach_tolerance_rad


def timed_step(ctrl, q, p, R, times_ms: list) -> np.ndarray | None:
    """One ``step_to_pose`` call, its (wall, CPU) time appended (ms); None if it raised
    ControllerError. The CPU time (this thread's) leaves out waiting for a core."""
    t, c = time.perf_counter(), time.thread_time()
    try:
        q_new = ctrl.step_to_pose(q, p, R)
    except ControllerError:
        q_new = None
    times_ms.append(((time.perf_counter() - t) * 1e3, (time.thread_time() - c) * 1e3))
    return q_new


def run_jumps(ctrl, targets, ticks: int) -> dict:
    """From the ready pose, each target for up to ``ticks`` ticks (1: one call per target)."""
    times, false_unreachable, q = [], 0, READY_Q.copy()
    for p, R in targets:
        for _ in range(ticks):
            q_new = timed_step(ctrl, q, p, R, times)
            if q_new is None:
                false_unreachable += reachable_from_ready(ctrl, p, R)
                break
            q = q_new
            e_p, e_r = ctrl.pose_error(*ctrl.fk(q), p, R)
            if e_p < 1e-3 and e_r < 1e-2:
                break
    return {"calls": len(times), "false_unreachable": false_unreachable, **percentiles(times)}


def run_random_starts(ctrl, targets, rng) -> dict:
    times, false_unreachable = [], 0
    for p, R in targets:
        p0, R0 = draw_targets(ctrl, 1, rng)[0]
        p0[2] = rng.uniform(*START_HEIGHT_RANGE_M)
        q0 = ctrl.solve(READY_Q, p0, R0)
        if timed_step(ctrl, q0, p, R, times) is None:
            false_unreachable += reachable_from_ready(ctrl, p, R)
    return {"calls": len(times), "false_unreachable": false_unreachable, **percentiles(times)}


def percentiles(times_ms) -> dict:
    """p50/p99/max of (wall, CPU) times in ms."""
    t = np.asarray(times_ms).reshape(-1, 2)
    out = {}
    for i, kind in enumerate(("wall", "cpu")):
        out.update({f"{kind}_p50_ms": float(np.percentile(t[:, i], 50)),
                    f"{kind}_p99_ms": float(np.percentile(t[:, i], 99)), f"{kind}_max_ms": float(t[:, i].max())})
    return out


def plan_from_ready(ctrl, task: TaskConfig) -> dict:
    p, R = ctrl.target_pose((*task.pusher_start_xy_m, 0.0))
    t = time.perf_counter()
    path = ctrl.plan_to_pose(READY_Q, p, R, max_ticks=400)
    ms = (time.perf_counter() - t) * 1e3
    travel = np.abs(np.diff(np.vstack([READY_Q, *path]), axis=0)).sum(axis=0)
    return {"ticks": len(path), "plan_ms": ms, "travel_rad": [round(float(v), 3) for v in travel],
            "q_final": [round(float(v), 3) for v in path[-1]]}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", type=int, default=200)
    ap.add_argument("--ticks", type=int, default=20, help="chase: most ticks per target")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=pathlib.Path)
    args = ap.parse_args(argv)
    task = TaskConfig()
    ctrl = CartesianController(task=task)
    rng = np.random.default_rng(args.seed)
    targets = draw_targets(ctrl, args.targets, rng)
    ctrl.step_to_pose(READY_Q, *targets[0])          # warm-up (imports, first QP)
    gc.collect()
    out = {"jumps": run_jumps(ctrl, targets, 1), "chase": run_jumps(ctrl, targets, args.ticks),
           "random_starts": run_random_starts(ctrl, targets, rng), "plan_from_ready": plan_from_ready(ctrl, task)}
    for name in ("jumps", "chase", "random_starts"):
        r = out[name]
        print(f"{name:14s} {r['calls']:5d} calls  false unreachable {r['false_unreachable']:3d}  " + "  ".join(
            f"{k} p50/p99/max {r[f'{k}_p50_ms']:.2f}/{r[f'{k}_p99_ms']:.2f}/{r[f'{k}_max_ms']:.2f} ms"
            for k in ("wall", "cpu")))
    pl = out["plan_from_ready"]
    print(f"plan_to_pose from the ready pose: {pl['ticks']} ticks, {pl['plan_ms']:.1f} ms, "
          f"travel per joint {pl['travel_rad']} rad, final q {pl['q_final']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
