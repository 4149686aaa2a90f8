"""Time eval.py: the scripted pusher on all five objects x N episodes (default 50).

Runs eval.py as a fresh process (what a user waits for: imports, scene builds, JIT
compilation, episodes) and prints one line with the wall time, the time inside eval.py
(from its JSON), the per-object times and the control-step rate.

  python bench/bench_eval.py [--episodes 50] [--backend mujoco] [--policy scripted|CKPT]
                             [--cold]   # empty JAX compile cache (first run on a machine)
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parent.parent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--backend", choices=["mujoco", "mjx"], default="mujoco")
    ap.add_argument("--policy", default="scripted", help="'scripted' or a checkpoint directory")
    ap.add_argument("--cold", action="store_true", help="use an empty JAX compilation cache")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        js = pathlib.Path(tmp) / "r.json"
        who = ["--policy", "scripted"] if a.policy == "scripted" else ["--checkpoint", a.policy]
        cmd = [sys.executable, str(REPO / "eval.py"), *who, "--episodes", str(a.episodes),
               "--backend", a.backend, "--no-figures", "--quiet", "--json", str(js)]
        env = dict(os.environ)
        if a.cold:
            env["PUSHJAX_JAX_CACHE"] = str(pathlib.Path(tmp) / "jax-cache")
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, env=env)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            print(p.stdout + p.stderr, file=sys.stderr)
            return p.returncode
        rep = json.loads(js.read_text())
    objs = rep["objects"]
    steps = sum(e["steps"] for o in objs.values() for e in o["per_episode"])
    loop_s = sum(o["wall_s"] for o in objs.values())
    succ = " ".join(f"{k}={v['success_rate']:.2f}" for k, v in objs.items())
    per = " ".join(f"{k}={v['wall_s']:.1f}s" for k, v in objs.items())
    print(f"bench_eval: {a.policy} on {rep['physics']}, {len(objs)} objects x {a.episodes} episodes"
          f"{' (cold JAX cache)' if a.cold else ''}: {wall:.1f} s wall (process), "
          f"{rep['wall_time_s']:.1f} s in eval.py, {loop_s:.1f} s in episodes ({per}); "
          f"{steps} control steps, {steps / loop_s:.0f} steps/s; "
          f"success {succ}; "
          f"{os.cpu_count()} CPUs, {platform.processor() or platform.machine()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
