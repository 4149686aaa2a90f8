"""Traced programs kept between runs, so that a warm start does not trace the physics again.

XLA's persistent cache (``pushjax.compile_cache``) keeps *compiled* executables, but a run must
still trace and lower its program to find the cache entry: for the training program that is the
MJX step traced under ``vmap`` and ``scan``, ~8 s of Python on this project's 2-core CPU every
run, warm or not. This cache keeps the *lowered* program (StableHLO, serialized by
``jax.export``) in ``<compile cache>/programs/``; a hit deserializes it (well under a second)
and compiles it, which XLA's cache turns into a load.

The key (SHA-256) holds everything that decides the traced program:

* ``parts``: what the caller names (the training configuration without its seed, the layout);
* the source: every ``*.py`` file of the ``pushjax`` package and every file under ``mjcf/``
  (the scene is built from them);
* the versions of jax, jaxlib, mujoco, mujoco-mjx, brax, flax and optax, and the JAX settings
  that change tracing (x64, default matmul precision);
* the backend, the device kind and count, and each argument's shape, dtype and sharding.

A changed file, version, option or shape is a different key (a miss: the program is traced,
exported and stored). Entries are never invalidated in place, only added; delete the directory
to reclaim the space (~0.6 MB per program).

Not for MJX-Warp: Warp registers its kernels with JAX while the program is traced, so a Warp
program is traced in every process (``cacheable`` says so). Off with ``PUSHJAX_PROGRAM_CACHE=0``
or with the XLA cache (``--no-compile-cache``). Exporting needs ``flatbuffers`` (a dependency);
where it fails the program is traced and compiled as usual, and the reason is reported.
"""
from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import os
import pathlib
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import jax

from pushjax.atomic import atomic_write

OFF = ("0", "off", "false", "no")
ROOT = pathlib.Path(__file__).resolve().parents[2]          # the repository (mjcf/ beside pushjax/)
PACKAGES = ("jax", "jaxlib", "mujoco", "mujoco-mjx", "brax", "flax", "optax")


def enabled(compile_cache_dir: str | None) -> bool:
    """Whether to use the cache: an XLA cache directory is set and PUSHJAX_PROGRAM_CACHE is not off."""
    return compile_cache_dir is not None and os.environ.get("PUSHJAX_PROGRAM_CACHE", "").strip().lower() not in OFF


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 over the package's Python files and the MJCF tree (paths and contents)."""
    h = hashlib.sha256()
    files = sorted((ROOT / "pushjax").rglob("*.py")) + sorted(p for p in (ROOT / "mjcf").rglob("*") if p.is_file())
    for p in files:
        h.update(str(p.relative_to(ROOT)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def _versions() -> str:
    out = []
    for name in PACKAGES:
        try:
            out.append(f"{name}={importlib.metadata.version(name)}")
        except importlib.metadata.PackageNotFoundError:
            out.append(f"{name}=none")
    return ",".join(out)


def program_key(name: str, parts: Sequence[str], leaves: Sequence[Any], donate: Sequence[int]) -> str:
    """The cache key of program ``name`` for these arguments (see the module docstring)."""
    dev = jax.devices()
    h = hashlib.sha256()
    for item in (name, *parts, source_digest(), _versions(), jax.default_backend(), dev[0].device_kind,
                 str(len(dev)), str(jax.config.jax_enable_x64), str(jax.config.jax_default_matmul_precision),
                 str(tuple(donate))):
        h.update(item.encode())
        h.update(b"\0")
    for x in leaves:
        h.update(f"{jax.typeof(x)}|{getattr(x, 'sharding', None)}".encode())
    return h.hexdigest()[:32]


@dataclass
class Compiled:
    """A compiled program over pytrees, and how it was obtained."""

    call: Callable[..., Any]
    seconds: float
    source: str            # "cache" (deserialized), "traced" (exported and stored) or "traced (why)"


def compile_program(fn: Callable, args: tuple, *, out_like: Any, donate_argnums: Sequence[int] = (),
                    name: str, parts: Sequence[str] = (), cache_dir: str | None = None) -> Compiled:
    """Compile ``fn(*args)`` (a function of pytrees whose output has the tree structure of
    ``out_like``) ahead of time, through the program cache in ``cache_dir`` when it is given.
    ``donate_argnums`` index ``args`` as in ``jax.jit``. The returned ``call`` takes and returns
    pytrees like ``fn``."""
    t0 = time.perf_counter()
    leaves, in_tree = jax.tree.flatten(args)
    out_tree = jax.tree.structure(out_like)
    bounds = [0]
    for a in args:
        bounds.append(bounds[-1] + len(jax.tree.leaves(a)))
    donate = tuple(i for a in donate_argnums for i in range(bounds[a], bounds[a + 1]))

    def flat(*lv):
        return jax.tree.leaves(fn(*jax.tree.unflatten(in_tree, lv)))

    def wrap(compiled):
        return lambda *a: jax.tree.unflatten(out_tree, compiled(*jax.tree.leaves(a)))

    if cache_dir is None:
        compiled = jax.jit(flat, donate_argnums=donate).lower(*leaves).compile()
        return Compiled(wrap(compiled), time.perf_counter() - t0, "traced")

    path = pathlib.Path(cache_dir) / "programs" / f"{name}-{program_key(name, parts, leaves, donate)}.exported"
    exported, source = None, "traced"
    if path.exists():
        try:
            exported = jax.export.deserialize(bytearray(path.read_bytes()))
            source = "cache"
        except Exception as e:  # noqa: BLE001  (a truncated or foreign file: trace again)
            source = f"traced (unreadable cache entry: {type(e).__name__})"
    if exported is None:
        try:
            exported = jax.export.export(jax.jit(flat))(*leaves)
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write(path, bytes(exported.serialize()))
        except Exception as e:  # noqa: BLE001  (no flatbuffers, an unexportable custom call, ...)
            compiled = jax.jit(flat, donate_argnums=donate).lower(*leaves).compile()
            why = str(e).splitlines()[0][:120] if str(e) else type(e).__name__
            return Compiled(wrap(compiled), time.perf_counter() - t0, f"traced (not cached: {why})")
    compiled = jax.jit(exported.call, donate_argnums=donate).lower(*leaves).compile()
    return Compiled(wrap(compiled), time.perf_counter() - t0, source)
