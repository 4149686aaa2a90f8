"""Shared fixtures. Environments are module/session scoped: building one compiles the scene,
solves the home IK and (for MJX) compiles kernels, which dominates test time."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def c_env():
    from pushjax.config import EnvConfig
    from pushjax.mujoco_env import MujocoPushEnv

    return MujocoPushEnv(EnvConfig())


@pytest.fixture(scope="session")
def mjx_env():
    """A small-batch MJX environment on the CPU backend (warp where installed)."""
    from pushjax.config import EnvConfig
    from pushjax.mjx_env import PushEnv

    return PushEnv(EnvConfig(impl="auto"), max_worlds=4)
