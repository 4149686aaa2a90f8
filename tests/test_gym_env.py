"""pushjax.gym_env: the C MuJoCo task behind the Gymnasium API."""
from __future__ import annotations

import importlib.util

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from pushjax import gym_env  # noqa: E402  (registers the ids)
from pushjax.gym_env import PandaPushEnv, ResetNeeded, episode_key  # noqa: E402


@pytest.fixture(scope="module")
def env():
    e = PandaPushEnv()
    yield e
    e.close()


@pytest.mark.filterwarnings("ignore:.*Box observation space .*infinity")  # positions are unbounded
def test_passes_gymnasiums_env_checker(env):
    from gymnasium.utils.env_checker import check_env

    check_env(env.unwrapped, skip_render_check=True)


def test_ids_are_registered_and_make_builds_them():
    assert gymnasium.spec("pushjax/PandaPushBaseline-v0").kwargs == {"reward": "baseline"}
    e = gymnasium.make("pushjax/PandaPushContact-v0", max_steps=3)
    try:
        assert e.unwrapped.task.reward == "contact" and e.unwrapped.task.max_steps == 3
        obs, _ = e.reset(seed=0)
        assert obs.shape == (7,) and obs.dtype == np.float32
        flags = [e.step(np.zeros(3, np.float32))[2:4] for _ in range(3)]
        assert flags == [(False, False), (False, False), (False, True)]  # truncated at max_steps
    finally:
        e.close()


def test_registration_survives_a_second_import():
    """The module's code run again (a second copy, not a reload: the classes stay as they are)."""
    spec = importlib.util.spec_from_file_location("pushjax_gym_env_again", gym_env.__file__)
    spec.loader.exec_module(importlib.util.module_from_spec(spec))
    gym_env.register_envs()
    assert set(gym_env.ENV_IDS) <= set(gymnasium.registry)
    assert gymnasium.spec("pushjax/PandaPushContact-v0").entry_point == "pushjax.gym_env:PandaPushEnv"


def test_same_seed_same_episode_as_eval(env, c_env):
    a, info_a = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    c, _ = env.reset(seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    # The key of eval.py --seed 7's first episode on C MuJoCo.
    from pushjax.evaluation.runner import mujoco_keys

    np.testing.assert_array_equal(np.asarray(episode_key(7, 0)), mujoco_keys(7, 1)[0])
    np.testing.assert_array_equal(a, c_env.reset(mujoco_keys(7, 1)[0]).astype(np.float32))
    assert info_a["target_xy"].tolist() == pytest.approx([0.50, -0.10])


def test_unseeded_resets_continue_the_seeded_sequence(env):
    env.reset(seed=11)
    second = env.reset()[0]
    env.reset(seed=11)
    np.testing.assert_array_equal(env.reset()[0], second)


def test_rewards_are_the_mujoco_envs(env, c_env):
    """A fixed action sequence: the same observations and rewards as MujocoPushEnv."""
    actions = [np.array(a, np.float32) for a in ([0.0, -1.0, 0.0], [0.5, -0.5, 0.2], [-1.0, 0.0, -0.3])] * 4
    obs, _ = env.reset(seed=5)
    ref = c_env.reset(episode_key(5, 0))
    np.testing.assert_array_equal(obs, ref.astype(np.float32))
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        ref, done, ref_info = c_env.step(a)
        assert reward == ref_info.reward == info["reward"]
        np.testing.assert_array_equal(obs, ref.astype(np.float32))
        assert (terminated or truncated) == done
        if done:
            break


def test_success_terminates_and_step_after_the_end_is_refused(env):
    from pushjax.policy import load_policy

    pol = load_policy("scripted", env.task)
    obs, info = env.reset(seed=0)
    for _ in range(env.task.max_steps):
        obs, _, terminated, truncated, step = env.step(pol.act(obs, info["target_xy"]).astype(np.float32))
        if terminated or truncated:
            break
    assert terminated and not truncated and step["success"] and step["is_success"]
    assert step["d2"] <= env.task.success_radius_m and step["steps"] < env.task.max_steps
    with pytest.raises(ResetNeeded, match="call reset"):
        env.step(np.zeros(3, np.float32))


def test_randomized_target_is_appended_to_the_observation():
    e = PandaPushEnv(reward="baseline", object_name="triangle", randomize_target=True)
    obs, info = e.reset(seed=2)
    assert e.observation_space.shape == (9,) and obs.shape == (9,)
    np.testing.assert_allclose(obs[7:], info["target_xy"], atol=1e-6)
    assert e.sim.core.scene.object_name == "triangle" and e.task.reward == "baseline"


def test_object_yaw_option_appends_cos_and_sin():
    e = PandaPushEnv(observe_object_yaw=True)
    obs, info = e.reset(seed=1)
    assert e.observation_space.shape == (9,) and obs.shape == (9,)
    yaw = info["object_yaw"]  # the episode's drawn yaw (Table 1), not the view's own reading
    assert abs(yaw) > 1e-3
    np.testing.assert_allclose(obs[7:], [np.cos(yaw), np.sin(yaw)], atol=1e-6)


def test_object_shape_option_appends_the_descriptor():
    from pushjax import footprint
    e = PandaPushEnv(observe_object_shape=6)
    obs, info = e.reset(seed=1)
    assert e.observation_space.shape == (13,) and obs.shape == (13,)
    np.testing.assert_allclose(obs[7:], footprint.support(e.sim.core.ids.footprint_xy, info["object_yaw"], 6, np),
                               atol=1e-6)


@pytest.mark.parametrize("kwargs,words", [
    (dict(reward="shaped"), "unknown reward 'shaped'"),
    (dict(render_mode="human"), "render_mode 'human' is not supported"),
    (dict(max_steps=0), "max_steps must be >= 1"),
    (dict(observe_object_shape=-2), "observe_object_shape"),
])
def test_bad_options_are_one_line_errors(kwargs, words):
    with pytest.raises(ValueError) as exc:
        PandaPushEnv(**kwargs)
    assert words in str(exc.value) and len(str(exc.value).splitlines()) == 1


def test_bad_action_and_seed(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="seed must be"):
        env.reset(seed=2**32)
