"""Control steps per second of the vectorized PushEnv (contact reward), and where the time goes.

  python bench/bench_env.py --envs 64 1024 4096 8192 --impl jax --json out.json   # GPU (device run)
  python bench/bench_env.py --cpu-mujoco                                           # C MuJoCo, this CPU
  python bench/bench_env.py --envs 4096 --variants shipped ls4 nolimit --breakdown-at 0   # physics variants
  python bench/bench_env.py --envs 1024 --impl warp --family-count 30             # a family scene
  XLA_FLAGS=... python bench/bench_env.py ...      # XLA flags are recorded in each row

A control step = IK + 10 physics substeps + contact sensors + reward + observation.
Breakdown (separately jitted pieces, same batch): the 10 physics substeps alone, one physics
step, one collision pass (MJX-JAX), IK alone, reward and observation alone. Each size compiles
once (reset + the timed 10-step scan); the breakdown compiles its pieces separately.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import pathlib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import jax
import jax.numpy as jnp
import numpy as np


def timeit(fn, *args, reps=10):
    out = fn(*args)
    jax.block_until_ready(out)
    t = time.perf_counter()
    for _ in range(reps):
        out = fn(*args)
    jax.block_until_ready(out)
    return (time.perf_counter() - t) / reps


def bench_mjx(n_envs: list[int], impl: str, reps: int, breakdown_at: int, variant: str = "shipped",
              family_count: int = 0) -> list[dict]:
    """``family_count`` 0: the block scene; N: the ``train`` family of N shapes (one active per
    world, the others parked: what ``train.py --object-family train --family-count N`` steps)."""
    from mujoco import mjx
    from mujoco.mjx._src.collision_driver import collision
    from physics_variants import VARIANTS
    from pushjax import task
    from pushjax import mjx_env
    from pushjax.config import EnvConfig
    from pushjax.mjx_env import PushEnv
    from pushjax.task_model import TaskModel

    cfg = (EnvConfig(impl=impl, object_family="train", family_count=family_count) if family_count
           else EnvConfig(impl=impl))
    rows = []
    for n in n_envs:
        scene = TaskModel._build_scene(cfg)
        VARIANTS[variant].apply(scene.model)
        env = PushEnv(cfg, scene=scene, max_worlds=n)
        reset = jax.jit(jax.vmap(env.reset))

        def run(s, a):  # 10 control steps in one program: no per-step dispatch in the timing
            def body(s, _):
                s = jax.vmap(env.step)(s, a)
                return s, s.reward
            return jax.lax.scan(body, s, None, length=10)

        run = jax.jit(run)
        t0 = time.perf_counter()  # one compile per size: reset + the timed scan
        state = reset(jax.random.split(jax.random.PRNGKey(0), n))
        act = jax.random.uniform(jax.random.PRNGKey(1), (n, 3), minval=-1, maxval=1)
        jax.block_until_ready(run(state, act))
        compile_s = time.perf_counter() - t0
        dt = timeit(run, state, act, reps=reps) / 10
        row = dict(envs=n, impl=impl, control_steps_per_s=n / dt, ms_per_control_step=dt * 1e3,
                   compile_s=compile_s, device=str(jax.devices()[0].device_kind), variant=variant,
                   substeps=env.core.substeps, xla_flags=os.environ.get("XLA_FLAGS", ""),
                   family_count=family_count)
        if impl == "warp":
            row.update(naconmax_per_world=mjx_env.WARP_NACONMAX, njmax=mjx_env.WARP_NJMAX,
                       graph_mode=mjx_env.WARP_GRAPH_MODE or "default")
        print(json.dumps(row), flush=True)  # before the breakdown, which compiles more
        rows.append(row)
        if n != breakdown_at:
            continue
        # Breakdown (one batch size: each piece compiles separately; cheapest first, each
        # printed as it lands so a time box that runs out keeps what was measured).
        m = env._model(jnp.asarray(0.35), jnp.asarray(0.75))

        def rew(d, tgt):
            v = env._view(d, tgt)
            return task.evaluate_step(v, v, env.cfg.task, jnp).reward, task.observe(v, env.cfg.task, jnp)

        pieces = [
            ("ik_ms", jax.vmap(lambda d, a: env.core.joint_targets(d.qpos[env.core.ids.arm_qpos_adr],
                                                                   jnp.array([0.5, 0.2, 0.0]) + 0.01 * a)),
             (state.pipeline_state, act)),
            ("reward_obs_ms", jax.vmap(rew), (state.pipeline_state, state.info["target"])),
        ]
        if impl == "jax":  # collision detection alone (MJX-JAX's collision driver)
            pieces.append(("one_collision_ms", jax.vmap(lambda d: collision(m, d)), (state.pipeline_state,)))
        pieces += [
            ("one_physics_step_ms", jax.vmap(lambda d: mjx.step(m, d)), (state.pipeline_state,)),
            ("physics_ms", jax.vmap(lambda d: jax.lax.fori_loop(0, env.core.substeps, lambda _, x: mjx.step(m, x), d)),
             (state.pipeline_state,)),
        ]
        for key, fn, args in pieces:
            row[key] = timeit(jax.jit(fn), *args, reps=reps) * 1e3
            print(json.dumps({"envs": n, key: row[key]}), flush=True)
    return rows


def bench_cpu_mujoco(steps: int) -> dict:
    from pushjax.config import EnvConfig
    from pushjax.mujoco_env import MujocoPushEnv

    env = MujocoPushEnv(EnvConfig())
    rng = np.random.default_rng(0)
    env.reset(jax.random.PRNGKey(0))
    env.step(np.zeros(3))
    t = time.perf_counter()
    for i in range(steps):
        _, done, _ = env.step(rng.uniform(-1, 1, 3))
        if done:
            env.reset(jax.random.PRNGKey(i))
    dt = (time.perf_counter() - t) / steps
    row = dict(envs=1, impl="C MuJoCo", control_steps_per_s=1 / dt, ms_per_control_step=dt * 1e3)
    print(json.dumps(row), flush=True)
    return row


def main() -> int:
    from physics_variants import VARIANTS
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--envs", type=int, nargs="+", default=[64, 1024, 4096, 8192])
    p.add_argument("--impl", default="jax", choices=("jax", "warp"))
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--breakdown-at", type=int, default=4096, help="batch size for the time breakdown")
    p.add_argument("--cpu-mujoco", action="store_true", help="time the C MuJoCo path instead")
    p.add_argument("--variants", nargs="+", default=["shipped"], choices=sorted(VARIANTS),
                   help="physics variants from bench/physics_variants.py (shipped = mjcf/arena.xml); "
                        "each is timed at every --envs size")
    p.add_argument("--warp-naconmax", type=int, help="Warp contact slots per world (default: pushjax.mjx_env)")
    p.add_argument("--warp-njmax", type=int, help="Warp constraint rows per world (default: pushjax.mjx_env)")
    p.add_argument("--warp-graph-mode", choices=("NONE", "JAX", "WARP", "WARP_STAGED", "WARP_STAGED_EX"),
                   help="CUDA graph capture mode of MJX-Warp (default: MJX's, WARP on a GPU)")
    p.add_argument("--family-count", type=int, default=0, metavar="N",
                   help="time the scene of --object-family train --family-count N (default 0: the block)")
    p.add_argument("--json", help="write the rows here")
    a = p.parse_args()
    if a.family_count < 0 or a.family_count == 1:
        p.error("--family-count must be 0 (the block) or >= 2")
    from pushjax import mjx_env
    for name, value in (("WARP_NACONMAX", a.warp_naconmax), ("WARP_NJMAX", a.warp_njmax),
                        ("WARP_GRAPH_MODE", a.warp_graph_mode)):
        if value is not None:
            setattr(mjx_env, name, value)
    if a.cpu_mujoco:
        rows = [bench_cpu_mujoco(2000)]
    else:
        rows = [r for v in a.variants
                for r in bench_mjx(a.envs, a.impl, a.reps, a.breakdown_at, v, a.family_count)]
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
