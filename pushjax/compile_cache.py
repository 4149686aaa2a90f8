"""JAX's persistent compilation cache, set up the same way by every command.

Where: ``$PUSHJAX_JAX_CACHE`` (a directory, or ``0`` / ``off`` to disable), else JAX's own
``$JAX_COMPILATION_CACHE_DIR``, else ``~/.cache/pushjax/xla``. A cache directory already set in
JAX's configuration is kept.

When: everywhere, except that ``cpu=False`` leaves it off on a CPU backend (training on the CPU
runs MJX-Warp, whose kernels live outside XLA's programs; the CPU evaluation's programs are
plain XLA and cache well).
"""
from __future__ import annotations

import os
import pathlib

OFF = ("0", "off", "false", "no")
_active_dir: str | None = None  # the directory the last enable_compile_cache call turned on


def active_dir() -> str | None:
    """The cache directory turned on by ``enable_compile_cache`` in this process (None: off or
    never enabled, e.g. ``--no-compile-cache``); the program cache lives beside it."""
    return _active_dir


def enable_compile_cache(*, disabled: bool = False, cpu: bool = True) -> str | None:
    """Turn the cache on (see the module docstring); returns the directory in use, or None."""
    import jax  # noqa: PLC0415

    global _active_dir
    _active_dir = None
    setting = os.environ.get("PUSHJAX_JAX_CACHE", "").strip()
    if disabled or setting.lower() in OFF:
        return None
    if not cpu and jax.default_backend() == "cpu":
        return None
    if jax.config.jax_compilation_cache_dir:
        _active_dir = jax.config.jax_compilation_cache_dir
        return _active_dir
    path = pathlib.Path(setting or os.environ.get("JAX_COMPILATION_CACHE_DIR")
                        or pathlib.Path.home() / ".cache" / "pushjax" / "xla").expanduser()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None  # unwritable home: run without the cache
    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", -1)
    _active_dir = str(path)
    return str(path)
