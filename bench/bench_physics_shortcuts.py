"""Do the cheap ways to a faster MJX step keep the task? Checked on C MuJoCo (CPU).

    python bench/bench_physics_shortcuts.py [--episodes 50] [--objects block triangle]

The GPU step is ~100 % physics (BENCHMARKS.md), so the levers are a longer timestep (fewer
substeps per 20 Hz control step) and fewer solver iterations. Each changes the physics the
policies were trained in. For each variant this plays the scripted reference pusher and the
shipped contact policy (``checkpoints/contact``) on eval.py's episode draws (seed 0) and prints success
(2 cm) and mean episode length. A variant that loses success would need retraining and its own
parity checks before it could buy throughput.
"""
from __future__ import annotations

import argparse
import dataclasses
import pathlib
import sys
from typing import Sequence

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


@dataclasses.dataclass(frozen=True)
class Variant:
    timestep_s: float
    iterations: int

    @property
    def label(self) -> str:
        return f"timestep {self.timestep_s * 1e3:g} ms, {self.iterations} solver iterations"


VARIANTS = (Variant(0.005, 6), Variant(0.01, 6), Variant(0.005, 3))  # first: the shipped physics


def run(variant: Variant, obj: str, policy_names: Sequence[str], episodes: int) -> list[tuple[float, float]]:
    """(success rate, mean steps) per policy, on eval.py's episode draws (seed 0)."""
    from pushjax.config import EnvConfig  # noqa: PLC0415
    from pushjax.evaluation.runner import mujoco_keys, run_mujoco_episode  # noqa: PLC0415
    from pushjax.mjx_env import TaskModel  # noqa: PLC0415
    from pushjax.mujoco_env import MujocoPushEnv  # noqa: PLC0415
    from pushjax.policy import load_policy  # noqa: PLC0415

    cfg = EnvConfig(object_name=obj)
    core = TaskModel(cfg)
    core.scene.model.opt.timestep = variant.timestep_s
    core.scene.model.opt.iterations = variant.iterations
    core.substeps = max(1, round(cfg.task.control_dt / variant.timestep_s))
    env = MujocoPushEnv(cfg, core=core)
    keys = mujoco_keys(0, episodes)
    rows = []
    for name in policy_names:
        policy = load_policy(name, cfg.task)
        results = [run_mujoco_episode(env, policy, keys[i])[0] for i in range(episodes)]
        rows.append((sum(r.success for r in results) / episodes, sum(r.steps for r in results) / episodes))
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--episodes", type=int, default=50, help="episodes per object, variant and policy (50, as eval.py)")
    p.add_argument("--objects", nargs="+", default=["block", "triangle"], help="objects (block triangle)")
    p.add_argument("--checkpoint", default=str(ROOT / "checkpoints" / "contact"),
                   help="trained policy to check besides the scripted pusher (checkpoints/contact)")
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    print("| physics | object | scripted success / steps | trained success / steps |")
    print("|---|---|---|---|")
    for variant in VARIANTS:
        for obj in args.objects:
            (s_rate, s_steps), (t_rate, t_steps) = run(variant, obj, ("scripted", args.checkpoint), args.episodes)
            print(f"| {variant.label} | {obj} | {s_rate:.2f} / {s_steps:.1f} | {t_rate:.2f} / {t_steps:.1f} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
