"""Shared fixtures. Environments are module/session scoped: building one compiles the scene,
solves the home IK and (for MJX) compiles kernels, which dominates test time."""
from __future__ import annotations

import ctypes.util
import os

# Offscreen rendering (videos, camera images) through OSMesa where it is installed
# (apt-get install libosmesa6). Setting MUJOCO_GL=osmesa without the library breaks
# `import mujoco`, so only set it when the library is there.
if "MUJOCO_GL" not in os.environ and ctypes.util.find_library("OSMesa"):
    os.environ["MUJOCO_GL"] = "osmesa"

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


@pytest.fixture(scope="session")
def dummy_checkpoint(tmp_path_factory):
    """An untrained checkpoint (random SAC policy, default TrainConfig): a valid directory
    for anything that loads checkpoints, without training."""
    import jax
    import jax.numpy as jnp
    from brax.training.acme import running_statistics, specs

    from pushjax.config import SACConfig, TrainConfig
    from pushjax.training import checkpoint
    from pushjax.training.networks import make_networks

    cfg = TrainConfig()
    obs, act = cfg.env.task.observation_size, cfg.env.task.action_size
    nets = make_networks(SACConfig(), obs, act)
    params = nets.policy_network.init(jax.random.PRNGKey(0))
    normalizer = running_statistics.init_state(specs.Array((obs,), jnp.float32))
    return checkpoint.save(tmp_path_factory.mktemp("ckpt") / "dummy", cfg, (normalizer, params),
                           env_steps=0, epoch=0)


@pytest.fixture
def franka_files(tmp_path):
    """``(object_tag_id) -> CLI args``: the calibration, camera intrinsics and object-tag files
    that ``python -m pushjax.real run --robot franka`` reads, written under ``tmp_path``."""
    import json

    import numpy as np

    from pushjax.real.handeye import HandEyeCalibration

    def make(object_tag_id: int = 0) -> list[str]:
        HandEyeCalibration(T_base_cam=np.eye(4)).save(tmp_path / "c.json")
        (tmp_path / "intr.json").write_text(json.dumps({"fx": 500, "fy": 500, "cx": 319.5, "cy": 239.5,
                                                        "width": 640, "height": 480}))
        (tmp_path / "tags.json").write_text(json.dumps([{"tag_id": object_tag_id, "size_m": 0.03,
                                                         "T_tag_object": np.eye(4).tolist(), "center_height_m": 0.04}]))
        return ["--calibration", str(tmp_path / "c.json"), "--intrinsics", str(tmp_path / "intr.json"),
                "--object-tags", str(tmp_path / "tags.json")]
    return make


@pytest.fixture
def count_compiles():
    """``with count_compiles() as n: ...``: ``n[0]`` is the XLA programs compiled inside the block
    (JAX's backend-compile event; a leak of any program shows, not only of one function's)."""
    import contextlib

    import jax

    counts, active = [0], [False]

    def listener(event, duration_secs, **kwargs):
        if active[0] and event == "/jax/core/compile/backend_compile_duration":
            counts[0] += 1

    jax.monitoring.register_event_duration_secs_listener(listener)

    @contextlib.contextmanager
    def block():
        counts[0], active[0] = 0, True
        try:
            yield counts
        finally:
            active[0] = False

    yield block
    active[0] = False
