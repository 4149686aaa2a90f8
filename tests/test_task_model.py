"""The shared task layer: the end-of-step function both envs call, and a robot path without
Brax or MJX."""
import dataclasses
import subprocess
import sys

import jax.numpy as jnp
import numpy as np

from pushjax import contact, task
from pushjax.config import TaskConfig
from pushjax.task_model import end_of_step


def _result(success=False, failure=False):
    z2 = np.zeros(2)
    view = task.TaskView(np.array([0.5, 0.1]), np.zeros(()), np.array([0.5, 0.3]), np.array([0.5, -0.1]),
                         contact.no_contact(np))
    res = task.evaluate_step(view, view, TaskConfig(), np)
    out = res.outcome._replace(success=np.asarray(success), failure=np.asarray(failure))
    return res._replace(outcome=out), z2


def test_nonfinite_velocity_alone_ends_the_step_with_zero_reward_and_observation():
    res, _ = _result(failure=True)
    obs = np.ones(7)
    end = end_of_step(res, obs, np.zeros(16), np.array([0.0, np.nan]), np)
    assert bool(end.nonfinite) and bool(end.terminal)
    assert float(end.reward) == 0.0 and np.all(end.obs == 0)
    assert not bool(end.failure)  # a failure is only counted on finite physics


def test_finite_step_passes_reward_and_flags_through():
    res, _ = _result(success=True)
    end = end_of_step(res, np.ones(7), np.zeros(16), np.zeros(15), np)
    assert bool(end.success) and bool(end.terminal) and not bool(end.nonfinite)
    assert float(end.reward) == float(res.reward) and np.all(end.obs == 1)


def test_the_robot_path_imports_neither_brax_nor_mjx():
    code = ("import sys, pushjax.real.robot, pushjax.real.controller, pushjax.mujoco_env; "
            "print([m for m in sys.modules if m.startswith(('brax', 'mujoco.mjx'))])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]"


def test_the_robot_cli_picks_osmesa_on_a_headless_machine():
    import os

    import pytest

    from pushjax.evaluation.video import osmesa_available
    if not osmesa_available() or not sys.platform.startswith("linux"):
        pytest.skip("needs OSMesa on Linux")
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY",
                                                              "WAYLAND_DISPLAY")}
    # a camera run (argument error right after the backend is chosen: nothing renders)
    code = ("import os\nfrom pushjax.real.__main__ import main\ntry:\n    main(['run', '--seed', '-1'])\n"
            "except SystemExit:\n    pass\nprint('GL=' + str(os.environ.get('MUJOCO_GL')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "GL=osmesa"


def test_the_robot_cli_renders_only_for_the_simulated_camera():
    from pushjax.real.__main__ import renders
    assert renders(["run"]) and renders(["run", "--perception", "camera"]) and renders(["calibrate", "--out", "c.json"])
    assert not renders(["--help"]) and not renders(["run", "--help"])
    assert not renders(["run", "--perception", "truth"]) and not renders(["run", "--perception=truth"])
    assert not renders(["run", "--robot", "franka"]) and not renders(["calibrate", "--robot", "franka"])
    assert not renders(["run", "--robot=franka"]) and not renders(["calibrate", "--robot=franka"])
    assert renders(["run", "--perception", "truth", "--perception", "camera"])   # argparse keeps the last
    assert not renders([]) and renders(["run", "--out", "calibrate"])


def test_every_arm_and_pose_shares_one_compiled_ik_program(count_compiles):
    """An evaluation builds one TaskModel per object and checkpoint; each eager IK solve once
    compiled (and JAX kept) a new program, and ~160 of them exhausted the process's memory maps."""
    from pushjax import task_model
    from pushjax.config import EnvConfig

    first = task_model.TaskModel(EnvConfig(object_name="block"))
    with count_compiles() as compiled:
        second = task_model.TaskModel(EnvConfig(object_name="triangle"))
        moved = task_model.TaskModel(EnvConfig(object_name="block", task=TaskConfig(pusher_start_xy_m=(0.45, 0.3))))
        other_arm = dataclasses.replace(first.kin, site_pos=first.kin.site_pos + np.array([0.0, 0.0, 0.01]))
        cfg = TaskConfig()
        shifted = task_model.home_posture(other_arm, cfg.pusher_start_xy_m, cfg.pusher_height_m, cfg.neutral_yaw_rad)
    assert compiled[0] == 0
    np.testing.assert_array_equal(first.q_home, second.q_home)
    assert not np.allclose(moved.q_home, first.q_home)
    assert not np.allclose(shifted, first.q_home)  # the arm is an argument: its values count
    p, _ = other_arm.fk(jnp.asarray(shifted))
    np.testing.assert_allclose(np.asarray(p), [*cfg.pusher_start_xy_m, cfg.pusher_height_m], atol=1e-4)
