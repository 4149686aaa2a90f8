"""Do the cheap ways to a faster MJX step keep the task? Checked on C MuJoCo (CPU) or on MJX.

    python bench/bench_physics_shortcuts.py [--episodes 50] [--objects block triangle] [--variants ...]
    python bench/bench_physics_shortcuts.py --backend mjx --impl jax --episodes 256   # on MJX (GPU)

The GPU step is ~100 % physics (BENCHMARKS.md), so the levers are a longer timestep (fewer
substeps per 20 Hz control step) and fewer solver iterations. Each changes the physics the
policies were trained in. For each variant this plays the scripted reference pusher and the
shipped contact policy (``checkpoints/contact``) on eval.py's episode draws (seed 0) and prints success
(2 cm) and mean episode length. A variant that loses success would need retraining and its own
parity checks before it could buy throughput.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
from typing import Sequence

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))


from physics_variants import VARIANTS, Variant  # noqa: E402  (bench/ is on sys.path)


def run(variant: Variant, obj: str, policy_names: Sequence[str], episodes: int,
        backend: str = "mujoco", impl: str = "auto") -> list[tuple[float, float]]:
    """(success rate, mean steps) per policy, on eval.py's episode draws (seed 0).

    backend "mujoco": C MuJoCo, one episode at a time; "mjx": all episodes batched on MJX
    (``impl`` jax or warp), through eval.py's MJX runner."""
    from pushjax.config import EnvConfig  # noqa: PLC0415
    from pushjax.evaluation.runner import MjxRunner, mujoco_keys, run_mujoco_episode  # noqa: PLC0415
    from pushjax.mjx_env import PushEnv  # noqa: PLC0415
    from pushjax.task_model import TaskModel  # noqa: PLC0415
    from pushjax.mujoco_env import MujocoPushEnv  # noqa: PLC0415
    from pushjax.policy import load_policy  # noqa: PLC0415
    from pushjax.scene import build_scene  # noqa: PLC0415

    cfg = EnvConfig(object_name=obj)

    def scene():
        sc = build_scene(obj)
        variant.apply(sc.model)
        return sc

    if backend == "mjx":
        runner = MjxRunner(impl, env_factory=lambda c, n: PushEnv(c, scene=scene(), max_worlds=n))

        def play(policy):
            return runner.run(policy, cfg, 0, episodes, object_name=obj).episodes
    else:
        env = MujocoPushEnv(cfg, core=TaskModel(cfg, scene()))
        keys = mujoco_keys(0, episodes)

        def play(policy):
            return [run_mujoco_episode(env, policy, keys[i])[0] for i in range(episodes)]
    rows = []
    for name in policy_names:
        results = play(load_policy(name, cfg.task))
        rows.append((sum(r.success for r in results) / episodes, sum(r.steps for r in results) / episodes))
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--episodes", type=int, default=50, help="episodes per object, variant and policy (50, as eval.py)")
    p.add_argument("--objects", nargs="+", default=["block", "triangle"], help="objects (block triangle)")
    p.add_argument("--checkpoint", default=str(ROOT / "checkpoints" / "contact"),
                   help="trained policy to check besides the scripted pusher (checkpoints/contact)")
    p.add_argument("--variants", nargs="+", default=["previous", "shipped", "dt10", "iter3"], choices=sorted(VARIANTS),
                   help="physics variants (bench/physics_variants.py); previous = the checkpoints' training physics, shipped = mjcf/arena.xml")
    p.add_argument("--backend", default="mujoco", choices=("mujoco", "mjx"),
                   help="mujoco: C MuJoCo (default); mjx: batched on MJX, the training simulator")
    p.add_argument("--impl", default="auto", choices=("auto", "jax", "warp"), help="MJX implementation for --backend mjx")
    p.add_argument("--policies", nargs="+", default=["scripted", "trained"], choices=("scripted", "trained"),
                   help="which policies to play (default both)")
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    print("| physics | object | scripted success / steps | trained success / steps |")
    print("|---|---|---|---|")
    for variant in (VARIANTS[v] for v in args.variants):
        for obj in args.objects:
            names = [n if n == "scripted" else args.checkpoint for n in args.policies]
            got = dict(zip(args.policies, run(variant, obj, names, args.episodes, args.backend, args.impl)))
            cells = [f"{got[k][0]:.2f} / {got[k][1]:.1f}" if k in got else "-" for k in ("scripted", "trained")]
            print(f"| {variant.label} | {obj} | {cells[0]} | {cells[1]} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
