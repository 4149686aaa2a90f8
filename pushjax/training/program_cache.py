"""Traced programs kept between runs, so that a warm start does not trace the physics again.

XLA's persistent cache (``pushjax.compile_cache``) keeps *compiled* executables, but a run must
still trace and lower its program to find the cache entry: for the training program that is the
MJX step traced under ``vmap`` and ``scan``, ~8 s of Python on this project's 2-core CPU every
run, warm or not. This cache keeps the *lowered* program (StableHLO, serialized by
``jax.export``) in ``<compile cache>/programs/``; a hit deserializes it (well under a second)
and compiles it, which XLA's cache turns into a load.

The key (SHA-256) holds everything that decides the traced program:

* ``parts``: what the caller names (for training: the settings without the seed or the run
  length, the layout, and a digest of the compiled scene: the MjModel's bytes and the task
  model's numbers, so an edited object file anywhere is a different key);
* the source: every ``*.py`` file under ``pushjax/`` and every file under ``mjcf/``;
* the versions of jax, jaxlib, mujoco, mujoco-mjx, brax, flax, optax and numpy, and the JAX
  settings that change tracing or partitioning (``JAX_SETTINGS``);
* the backend, the device kind and count, each argument's shape, dtype and sharding, and the
  argument and result tree structures.

A changed file, version, option or shape is a different key (a miss: the program is traced,
exported, compiled and then stored). A stored entry that fails to load, compile or match the
expected result shapes is deleted and traced again. Entries are only added; delete the
directory to reclaim the space (~0.6 MB per program). Not covered: an editable install of a
library whose code changes under the same version string (turn the cache off while developing
one).

Not for MJX-Warp: Warp registers its kernels with JAX while the program is traced, so a Warp
program is traced in every process. Off with ``PUSHJAX_PROGRAM_CACHE=0`` or with the XLA cache
(``--no-compile-cache``; only a cache turned on by ``pushjax.compile_cache`` counts). Exporting
needs ``flatbuffers`` (a dependency); where export fails the program is traced and compiled as
usual, and ``Compiled.source`` says why.
"""
from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import os
import pathlib
import pickle
import re
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import jax

from pushjax.atomic import atomic_write
from pushjax.compile_cache import OFF
ROOT = pathlib.Path(__file__).resolve().parents[2]          # the repository (mjcf/ beside pushjax/)
PACKAGES = ("jax", "jaxlib", "mujoco", "mujoco-mjx", "brax", "flax", "optax", "numpy")
# JAX settings that change what a traced program computes or how it is partitioned.
JAX_SETTINGS = ("jax_enable_x64", "jax_default_matmul_precision", "jax_use_shardy_partitioner",
                "jax_threefry_partitionable", "jax_default_prng_impl", "jax_softmax_custom_jvp")


def enabled(compile_cache_dir: str | None) -> bool:
    """Whether to use the cache: a local XLA cache directory is on and PUSHJAX_PROGRAM_CACHE is not off."""
    if compile_cache_dir is None or "://" in compile_cache_dir:  # e.g. gs://: XLA's, not ours
        return False
    return os.environ.get("PUSHJAX_PROGRAM_CACHE", "").strip().lower() not in OFF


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


def _settings() -> str:
    return ",".join(f"{k}={getattr(jax.config, k, None)}" for k in JAX_SETTINGS)


def _stable_repr(obj) -> str:
    """``str(obj)`` without memory addresses (tree structures hold static leaves' object reprs,
    e.g. MJX's wrapped numpy arrays, ``<... object at 0x7f...>``: their values come from the scene,
    which the caller's parts cover)."""
    return re.sub(r" at 0x[0-9a-fA-F]+", "", str(obj))


def program_key(name: str, parts: Sequence[str], leaves: Sequence[Any], donate: Sequence[int],
                trees: Sequence[Any] = ()) -> str:
    """The cache key of program ``name`` for these arguments (see the module docstring)."""
    dev = jax.devices()
    h = hashlib.sha256()
    for item in (name, *parts, source_digest(), _versions(), _settings(), jax.default_backend(),
                 dev[0].device_kind, str(len(dev)), str(tuple(donate)), *map(_stable_repr, trees)):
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


def compile_program(fn: Callable, args: tuple, *, out_like: Any = None, donate_argnums: Sequence[int] = (),
                    name: str, parts: Sequence[str] = (), cache_dir: str | None = None,
                    in_sharding=None) -> Compiled:
    """Compile ``fn(*args)`` (a function of pytrees whose output has the tree structure and the
    shapes of ``out_like``) ahead of time, through the program cache in ``cache_dir`` when it is
    given. ``donate_argnums`` index ``args`` as in ``jax.jit``; ``in_sharding``, if given, is the
    sharding every argument leaf is put in before each call (a device-mapped program over several
    devices: the mesh's ``NamedSharding``). The
    returned ``call`` takes and returns pytrees like ``fn``.

    ``out_like=None``: the result's structure is not known without tracing (e.g. a reset that
    builds the environment state); it is then stored beside the program (``NAME-KEY.tree``, a
    pickled ``PyTreeDef``: written and read by this cache only, under the same key and library
    versions) and checked against the program's result count when loaded.

    Failures never stop a run: an entry that does not deserialize, does not compile or does not
    produce ``out_like``'s shapes is deleted and the program traced again; an export that fails
    (no flatbuffers, a custom call without a stability guarantee) or cannot be stored falls back
    to tracing (``source`` says why)."""
    t0 = time.perf_counter()
    leaves, in_tree = jax.tree.flatten(args)
    out_leaves, out_tree = jax.tree.flatten(out_like) if out_like is not None else (None, None)
    result = {"tree": out_tree}  # the result structure: given, traced (flat) or loaded
    bounds = [0]
    for a in args:
        bounds.append(bounds[-1] + len(jax.tree.leaves(a)))
    donate = tuple(i for a in donate_argnums for i in range(bounds[a], bounds[a + 1]))
    jit_kw = {"donate_argnums": donate}

    def place(lv):
        # A device-mapped program is compiled for (and, when loaded, only runs on) the whole
        # mesh: arguments still on one device, or replicated, are moved there first (a no-op
        # for the program's own outputs, which are already split over the mesh).
        return lv if in_sharding is None else jax.device_put(lv, in_sharding)

    leaves = place(leaves)

    def flat(*lv):
        out, tree = jax.tree.flatten(fn(*jax.tree.unflatten(in_tree, lv)))
        result["tree"] = tree
        return out

    def wrap(compiled):
        tree = result["tree"]
        return lambda *a: jax.tree.unflatten(tree, compiled(*place(jax.tree.leaves(a))))

    def traced(why: str = "") -> Compiled:
        compiled = jax.jit(flat, **jit_kw).lower(*leaves).compile()
        return Compiled(wrap(compiled), time.perf_counter() - t0, f"traced ({why})" if why else "traced")

    def from_exported(exported):
        got = [(tuple(a.shape), a.dtype) for a in exported.out_avals]
        if out_leaves is not None:
            want = [(tuple(jax.numpy.shape(x)), jax.numpy.result_type(x)) for x in out_leaves]
            if got != want:
                raise ValueError(f"the stored program returns {len(got)} arrays unlike the expected {len(want)}")
        elif result["tree"].num_leaves != len(got):
            raise ValueError(f"the stored program returns {len(got)} arrays, its structure {result['tree'].num_leaves}")
        return jax.jit(exported.call, **jit_kw).lower(*leaves).compile()

    if cache_dir is None:
        return traced()
    path = pathlib.Path(cache_dir) / "programs" / \
        f"{name}-{program_key(name, parts, leaves, donate, (in_tree, out_tree, in_sharding))}.exported"
    tree_path = path.with_suffix(".tree")
    why = ""
    if path.exists():
        try:
            if out_like is None:
                result["tree"] = pickle.loads(tree_path.read_bytes())
            compiled = from_exported(jax.export.deserialize(bytearray(path.read_bytes())))
            return Compiled(wrap(compiled), time.perf_counter() - t0, "cache")
        except Exception as e:  # noqa: BLE001  (truncated, corrupted, foreign: drop it, trace again)
            path.unlink(missing_ok=True)
            tree_path.unlink(missing_ok=True)
            result["tree"] = out_tree
            why = f"unreadable cache entry removed: {type(e).__name__}"
    try:
        # Any custom call may be stored (e.g. cuSOLVER's on a GPU): an entry is only ever loaded
        # by the same jaxlib on the same device kind (the key), so cross-version stability is moot.
        exported = jax.export.export(jax.jit(flat, **jit_kw),
                                     disabled_checks=[jax.export.DisabledSafetyCheck.custom_call("ALL")])(*leaves)
        data = bytes(exported.serialize())
        compiled = from_exported(exported)
    except Exception as e:  # noqa: BLE001  (no flatbuffers, an unexportable custom call, ...)
        msg = str(e).splitlines()[0][:120] if str(e) else type(e).__name__
        return traced(f"not cached: {msg}")
    try:
        tree_bytes = pickle.dumps(result["tree"]) if out_like is None else None
    except Exception as e:  # noqa: BLE001  (a result node type that does not pickle: run it, do not store it)
        return Compiled(wrap(compiled), time.perf_counter() - t0, f"traced (not stored: {type(e).__name__})")
    try:  # stored only once it has compiled; the structure first (an entry is its .exported file)
        path.parent.mkdir(parents=True, exist_ok=True)
        if tree_bytes is not None:
            atomic_write(tree_path, tree_bytes)
        atomic_write(path, data)
    except OSError as e:
        why = f"not stored: {e.strerror or type(e).__name__}"
    return Compiled(wrap(compiled), time.perf_counter() - t0, f"traced ({why})" if why else "traced")
