"""Where a training run's startup goes before its first step (issue 14, the program cache).

Builds the learner of a preset and its compiled programs exactly as ``train.py`` does
(``build_learner``, ``jax.jit(learner.init)``, ``pushjax_sac.Program``), trains nothing, and
prints one JSON line: imports, environment (scene, MJX model, learner init), the programs'
compile seconds and where the chunk program came from (``cache`` or ``traced``). Run it twice
for a warm figure; ``PUSHJAX_PROGRAM_CACHE=0`` for the same without the program cache.

    PUSHJAX_JAX_CACHE=/tmp/jc python bench/bench_startup.py --preset fast --impl jax
"""
import time

T0 = time.time()

import argparse  # noqa: E402
import dataclasses as dc  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--preset", default="fast")
    p.add_argument("--impl", default="jax", choices=("jax", "warp"))
    args = p.parse_args()
    import jax  # noqa: PLC0415
    import jax.numpy as jnp  # noqa: PLC0415

    from pushjax.compile_cache import enable_compile_cache  # noqa: PLC0415
    from pushjax.training import learner as lrn  # noqa: PLC0415
    from pushjax.training import presets  # noqa: PLC0415
    from pushjax.training import pushjax_sac as ps  # noqa: PLC0415

    cache = enable_compile_cache()
    cfg = presets.PRESETS[args.preset]
    cfg = dc.replace(cfg, env=dc.replace(cfg.env, impl=args.impl))
    t1 = time.time()
    learner = ps.build_learner(cfg, 1)
    state = jax.jit(learner.init)(jax.random.PRNGKey(0))
    buf = lrn.replicate(learner.init_buffer(), 1)
    state_r = lrn.replicate(jax.tree.map(jnp.asarray, state), 1)
    jax.block_until_ready((state_r, buf))
    t2 = time.time()
    prog = ps.Program(learner, state_r, ps._env_keys(jax.random.PRNGKey(1), learner.plan), buf)
    jax.block_until_ready(prog.first_env_state)
    t3 = time.time()
    print(json.dumps({"preset": args.preset, "impl": args.impl, "device": jax.devices()[0].device_kind,
                      "xla_cache": cache, "program_cache": os.environ.get("PUSHJAX_PROGRAM_CACHE", "on"),
                      "imports": round(t1 - T0, 2), "environment": round(t2 - t1, 2),
                      "programs": round(t3 - t2, 2), "compile_s": prog.compile_s, "source": prog.chunk_source,
                      "reset_source": prog.reset_source}))


if __name__ == "__main__":
    main()
