"""Deployment proof in simulation: SimFranka + rendered camera + hand-eye calibration + policy.

    MUJOCO_GL=osmesa python bench/bench_deploy.py [--checkpoint DIR|scripted] [--trials 20]

1. Hand-eye calibration in the tagged scene (tag on the hand, stations from
   ``suggest_calibration_poses`` reached with mink); its error against the camera's true
   pose (which only this scoring step reads) must be <= 5 mm and <= 0.5 deg.
2. For each object (the training block and unseen shapes), ``--trials`` episodes drawn as in
   simulation (``randomization.draw_episode``), run by ``pushjax.real.deploy.run_loop`` with
   object poses from rendered camera images and the calibrated camera pose. A trial succeeds
   when the loop stops on success and the TRUE object position is within 2 cm of the target.
3. Prints success rates and per-tick compute (pose estimation + policy + IK; rendering, the
   stand-in for the camera, excluded): median and p99.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

os.environ.setdefault("MUJOCO_GL", "osmesa")
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

import jax  # noqa: E402
import numpy as np  # noqa: E402

from pushjax.real.cli import _task_and_policy  # noqa: E402
from pushjax.real.deploy import FixedRateClock, RunConfig, SafetyConfig, run_loop  # noqa: E402
from pushjax.real.sim_setup import calibrate_sim, make_sim_setup  # noqa: E402
from pushjax.real.pose_source import CameraPoseSource, TagPoseEstimator, sim_object_tags  # noqa: E402
from pushjax.real.sim_scene import true_T_base_cam  # noqa: E402
from pushjax.real.transforms import rotation_angle_deg  # noqa: E402


def main(argv=None) -> int:
    default_ckpt = "checkpoints/contact" if pathlib.Path("checkpoints/contact/checkpoint.json").exists() else "scripted"
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoint", default=default_ckpt)
    p.add_argument("--objects", nargs="+", default=["block", "square", "circle"])
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--calib-poses", type=int, default=12)
    p.add_argument("--max-ticks", type=int, default=200)
    p.add_argument("--latency-ticks", type=int, default=0)
    p.add_argument("--joint-noise", type=float, default=0.0)
    p.add_argument("--stop-radius", type=float, default=0.019,
                   help="the loop stops when the PERCEIVED object is this close (m): 1 mm inside the 2 cm "
                        "success radius, a margin for perception error; success is scored on the true pose")
    p.add_argument("--out", default="runs/bench_deploy")
    args = p.parse_args(argv)
    task, policy = _task_and_policy(args.checkpoint)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    t0 = time.time()
    setup = make_sim_setup(args.objects[0], task)
    calib = calibrate_sim(setup, n_poses=args.calib_poses, log=lambda m: None)
    T_true = true_T_base_cam(setup.robot.model, setup.robot.data)
    cal_mm = 1000 * float(np.linalg.norm(calib.T_base_cam[:3, 3] - T_true[:3, 3]))
    cal_deg = rotation_angle_deg(calib.T_base_cam, T_true)
    setup.close()
    calib.save(out / "calibration.json")
    print(f"calibration: {calib.n_pairs} pairs; error vs true camera {cal_mm:.2f} mm, {cal_deg:.3f} deg "
          f"({'PASS' if cal_mm <= 5 and cal_deg <= 0.5 else 'FAIL'} <= 5 mm / 0.5 deg)", flush=True)

    results, compute, perceive, pol_ms, ik_ms = {}, [], [], [], []
    safety = SafetyConfig(workspace_x_m=task.ee_x_range_m, workspace_y_m=task.ee_y_range_m)
    for obj in args.objects:
        clock_box = {}
        setup = make_sim_setup(obj, task, latency_ticks=args.latency_ticks, joint_noise_std=args.joint_noise,
                               clock=lambda: clock_box["c"].now())
        tags = sim_object_tags(setup.tagged)
        wins, rows = 0, []
        for i in range(args.trials):
            setup.robot.reset_episode(jax.random.PRNGKey(1000 + i))
            target = np.asarray(setup.robot.params.target_xy, float)
            clock = FixedRateClock(task.control_dt, realtime=False)
            clock_box["c"] = clock
            est = TagPoseEstimator(calib.T_base_cam, setup.camera.intrinsics, tags, refine_edges=False)
            cfg = RunConfig(max_ticks=args.max_ticks, target_xy=tuple(target), safety=safety,
                            success_radius_m=args.stop_radius)
            res = run_loop(setup.robot, CameraPoseSource(setup.camera, est), setup.controller, policy, task, clock, cfg)
            true_d2 = float(np.linalg.norm(setup.robot.object_xy() - target))
            ok = res.success and true_d2 < task.success_radius_m
            wins += ok
            compute += res.compute_ms
            perceive += res.perceive_ms
            pol_ms += res.policy_ms
            ik_ms += res.ik_ms
            rows.append({"trial": i, "success": ok, "cause": res.cause, "ticks": res.ticks, "true_d2_m": true_d2,
                         "perceived_d2_m": res.final_d2})
        setup.close()
        results[obj] = {"success_rate": wins / args.trials, "trials": rows}
        print(f"{obj:9s}: {wins}/{args.trials} = {100 * wins / args.trials:.0f}% "
              f"(median ticks {np.median([r['ticks'] for r in rows]):.0f}; "
              f"failures: {[r['cause'] for r in rows if not r['success']][:3]})", flush=True)

    def st(v):
        return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99))}
    summary = {"checkpoint": args.checkpoint, "calibration_error_mm": cal_mm, "calibration_error_deg": cal_deg,
               "compute_ms": st(compute), "perceive_ms": st(perceive), "policy_ms": st(pol_ms), "ik_ms": st(ik_ms),
               "objects": results, "wall_s": time.time() - t0}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    c = summary["compute_ms"]
    print(f"per-tick compute (pose estimation + policy + IK): median {c['median']:.2f} ms, p99 {c['p99']:.2f} ms "
          f"(perception {summary['perceive_ms']['median']:.2f}, policy {summary['policy_ms']['median']:.2f}, "
          f"IK {summary['ik_ms']['median']:.2f} ms medians); wall {summary['wall_s']:.0f} s")
    ok = all(r["success_rate"] >= 0.8 for r in results.values()) and cal_mm <= 5 and cal_deg <= 0.5
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
