"""Does the simulated arm track what the policy commands? (pushjax.arm_tracking)

  python bench/bench_tracking.py                                  # C MuJoCo + MJX, shipped arm
  python bench/bench_tracking.py --arms previous shipped --backends mujoco mjx --json out.json
  python bench/bench_tracking.py --profiles velocity velocity_acceleration step

Per arm (servo gains in mjcf/panda.xml) and motion-generator profile (pushjax.servo):
100 Cartesian goals over the workspace (yaws 0, +-0.75, +-1.5 rad), each streamed at the
policy's rate limits (2 cm and 0.1 rad per tick) from the previous goal and held 1 s; the
settled error (median / p95 / max, mm and deg), the settling time, substeps at a torque limit
and limit-to-limit torque flips (chatter). Plus, on the C MuJoCo env, the fraction of the
commanded motion that constant actions deliver (yaw 0.2 over 30 steps, yaw 1.0 over 10,
x 0.3 and y -0.3 over 30).

Targets (issue 13): every goal within 1 mm and 0.5 deg inside 0.5 s, no torque-limit chatter,
yaw actions of 0.2 deliver >= 90 % of the commanded yaw.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from pushjax.servo import SERVO_PROFILES  # noqa: E402  (numpy-free, no JAX import)

# The arm before 2026-12-15: servo gains (kp, kv) per joint, targets applied as steps.
PREVIOUS_GAINS = ((4500, 450), (4500, 450), (3500, 350), (3500, 350), (2000, 200), (2000, 200), (2000, 200))
ARMS = {"shipped": None, "previous": PREVIOUS_GAINS}


def set_gains(model, ids, gains) -> None:
    for a, (kp, kv) in zip(ids.arm_ctrl, gains):
        model.actuator_gainprm[a, 0] = kp
        model.actuator_biasprm[a, 1] = -kp
        model.actuator_biasprm[a, 2] = -kv


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                                allow_abbrev=False)
    p.add_argument("--arms", nargs="+", default=["shipped"], choices=sorted(ARMS),
                   help="servo gains: shipped (mjcf/panda.xml) or previous (before 2026-12-15)")
    p.add_argument("--profiles", nargs="+", default=None,
                   choices=SERVO_PROFILES,
                   help="motion-generator profiles (default: the shipped one; 'step' for the previous arm)")
    p.add_argument("--backends", nargs="+", default=["mujoco", "mjx"], choices=("mujoco", "mjx"))
    p.add_argument("--impl", default="auto", choices=("auto", "jax", "warp"), help="MJX backend")
    p.add_argument("--trials", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", help="write the rows here")
    a = p.parse_args()
    if a.trials < 1:
        p.error("--trials must be >= 1")

    from pushjax import arm_tracking
    from pushjax.config import EnvConfig
    from pushjax.mjx_env import PushEnv
    from pushjax.task_model import TaskModel
    from pushjax.mujoco_env import MujocoPushEnv
    from pushjax.scene import build_scene

    rows = []
    for arm in a.arms:
        profiles = a.profiles or (["step"] if arm == "previous" else [EnvConfig().task.servo_profile])
        for profile in profiles:
            base = EnvConfig(impl=a.impl)
            cfg = dataclasses.replace(base, task=dataclasses.replace(base.task, servo_profile=profile))
            scene = build_scene("block")
            if ARMS[arm] is not None:
                set_gains(scene.model, scene.ids, ARMS[arm])
            core = TaskModel(cfg, scene)
            trials = arm_tracking.make_trials(core, a.trials, a.seed)
            for backend in a.backends:
                t0 = time.perf_counter()
                if backend == "mujoco":
                    log = arm_tracking.run_mujoco(core, trials)
                    name = "C MuJoCo"
                else:
                    env = PushEnv(cfg, scene=scene, max_worlds=a.trials)
                    log = arm_tracking.run_mjx(env, trials)
                    name = f"MJX-{env.impl}"
                row = {"arm": arm, "profile": profile, "backend": name,
                       **arm_tracking.summarize(trials, log, cfg.task.control_dt),
                       "wall_s": round(time.perf_counter() - t0, 1)}
                if backend == "mujoco":
                    def factory():
                        e = MujocoPushEnv(cfg, core=core)
                        return e
                    row["yaw_delivered_at_0.2"] = arm_tracking.delivery(factory, [0, 0, 0.2])
                    row["yaw_delivered_at_1.0"] = arm_tracking.delivery(factory, [0, 0, 1.0], steps=10)
                    row["x_delivered_at_0.3"] = arm_tracking.delivery(factory, [0.3, 0, 0])
                    row["y_delivered_at_-0.3"] = arm_tracking.delivery(factory, [0, -0.3, 0])
                print(json.dumps(row), flush=True)
                rows.append(row)
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
