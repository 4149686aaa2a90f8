"""Sampled actions once the object has stalled (pushjax.stall_exploration): the trigger, the
draws, and the paths that use it (eval.py on C MuJoCo, the robot loop)."""
from __future__ import annotations

import json
import pathlib

import jax
import numpy as np
import pytest

from pushjax.config import ConfigError, StallExplorationConfig, TaskConfig
from pushjax.stall_exploration import StallExploringPolicy, object_still

REPO = pathlib.Path(__file__).resolve().parent.parent
FT30 = REPO / "checkpoints" / "contact_family_ft30"
TASK = TaskConfig()
MODE, SAMPLED = np.zeros(3), np.ones(3)


class _Fake:
    """A policy whose mode is zeros and whose every draw is ones (and records its keys)."""

    name, task = "fake", TASK

    def __init__(self):
        self.keys = []

    def act(self, obs, target_xy=None):
        return MODE

    def sample(self, obs, key, temperature=1.0):
        self.keys.append(np.asarray(key))
        return SAMPLED


def _obs(xy, d2=0.1, d1=0.05):
    """An Eq. 4 observation with the object at ``xy``, ``d2`` m from the target and ``d1`` m from the pusher."""
    return np.array([d1, d2, 0.0, xy[0], xy[1], 0.5, 0.3])


def _wrapped(steps=3, move_m=0.002, progress_steps=0):
    """The first trigger alone unless ``progress_steps`` > 0 (the slow-progress trigger too)."""
    cfg = StallExplorationConfig(steps=steps, move_m=move_m, progress_steps=progress_steps)
    pol = StallExploringPolicy(_Fake(), cfg, TASK)
    pol.policy.keys.clear()  # the draw compiled at construction
    pol.reset(jax.random.PRNGKey(0))
    return pol


def test_object_still_compares_every_position_with_the_last():
    assert object_still([(0.5, 0.1), (0.5015, 0.1), (0.501, 0.1)], 0.002)
    assert not object_still([(0.497, 0.1), (0.5, 0.1), (0.5, 0.1)], 0.002)


def test_the_mode_while_the_object_moves_and_a_draw_once_it_has_been_still():
    pol = _wrapped(steps=3)
    moving = [pol.act(_obs((0.5 + 0.01 * i, 0.1))) for i in range(6)]
    assert all((a == MODE).all() for a in moving)
    # it arrives at 0.56 and stays: still over 3 steps (4 positions) from the 4th observation there
    still = [pol.act(_obs((0.56, 0.1))) for _ in range(5)]
    assert [bool((a == SAMPLED).all()) for a in still] == [False, False, False, True, True]
    assert pol.sampled_steps == 2
    assert (pol.act(_obs((0.58, 0.1))) == MODE).all()  # it moved again: the mode


def test_no_draw_while_the_pusher_approaches_the_still_object():
    pol = _wrapped(steps=3)
    approach = [pol.act(_obs((0.5, 0.1), d1=0.15 - 0.01 * i)) for i in range(10)]
    assert all((a == MODE).all() for a in approach) and pol.sampled_steps == 0
    arrived = [pol.act(_obs((0.5, 0.1), d1=0.05)) for _ in range(5)]  # it stopped short: a stall
    assert [bool((a == SAMPLED).all()) for a in arrived] == [False, False, False, True, True]


def test_no_draw_within_the_success_radius():
    pol = _wrapped(steps=2)
    acts = [pol.act(_obs((0.5, 0.1), d2=0.5 * TASK.success_radius_m)) for _ in range(6)]
    assert all((a == MODE).all() for a in acts) and pol.sampled_steps == 0


def _creep(pol, n, per_step_m=0.0008, d1=0.03):
    """``n`` steps of an object creeping ``per_step_m`` a step toward the target (x and d2),
    the pusher ``d1`` from it: never still over 3 steps (2.4 mm > 2 mm), 8 mm in 10 steps."""
    return [bool((pol.act(_obs((0.5 + per_step_m * i, 0.1), d2=0.2 - per_step_m * i, d1=d1)) == SAMPLED).all())
            for i in range(n)]


def test_slow_progress_samples_once_its_window_is_full():
    drawn = _creep(_wrapped(progress_steps=10), 14)
    assert drawn == [False] * 10 + [True] * 4  # 11 observations span 10 steps


def test_without_the_slow_progress_trigger_a_creeping_object_keeps_the_mode():
    assert not any(_creep(_wrapped(progress_steps=0), 14))


def test_no_slow_progress_draw_while_the_object_closes_on_the_target():
    assert not any(_creep(_wrapped(progress_steps=10), 20, per_step_m=0.0011))  # 11 mm in 10 steps


def test_no_slow_progress_draw_while_the_pusher_approaches():
    pol = _wrapped(progress_steps=10)
    approach = [pol.act(_obs((0.5, 0.1), d2=0.2, d1=0.3 - 0.0015 * i)) for i in range(20)]  # 15 mm / 10 steps
    assert all((a == MODE).all() for a in approach) and pol.sampled_steps == 0


def test_the_still_trigger_looks_back_its_own_window_beside_a_longer_one():
    """steps 3 < progress_steps 10: the pusher closes 1.5 cm a step, then holds beside the still
    object; the still trigger fires 3 steps after it stops (the slow one only after 10)."""
    pol = _wrapped(steps=3, progress_steps=10)
    approach = [pol.act(_obs((0.5, 0.1), d1=0.15 - 0.015 * i)) for i in range(7)]  # to 6 cm, then 4.5
    held = [bool((pol.act(_obs((0.5, 0.1), d1=0.045)) == SAMPLED).all()) for _ in range(6)]
    assert all((a == MODE).all() for a in approach) and held == [False] * 3 + [True] * 3


def test_the_slow_trigger_looks_back_its_own_window_beside_a_longer_one():
    """steps 8 > progress_steps 2: the object creeps (never still), the pusher closes 3 mm a
    step: 6 mm over the slow window (slow), 2.4 cm over the still one's."""
    pol = _wrapped(steps=8, progress_steps=2)
    drawn = [bool((pol.act(_obs((0.5 + 0.001 * i, 0.1), d2=0.2 - 0.001 * i, d1=0.1 - 0.003 * i)) == SAMPLED).all())
             for i in range(10)]
    assert drawn == [False, False] + [True] * 8


def test_the_push_back_off_cycle_samples():
    """The cycle of contact_family_sync on vl07_irregular (BENCHMARKS.md "A second stall trigger"):
    the pusher 2-3.5 cm from the object, in and out every 3 steps, the object creeping 0.8 mm a
    step (never still over 5 steps). The window's d1 closes by 1.5 cm where it starts at the
    farthest point and ends at the nearest (every third step): those keep the mode."""
    pol = _wrapped(steps=5, progress_steps=10)
    d1 = [0.021, 0.028, 0.036] * 8
    drawn = [bool((pol.act(_obs((0.5 + 0.0008 * i, 0.1), d2=0.2 - 0.0008 * i, d1=d)) == SAMPLED).all())
             for i, d in enumerate(d1)]
    assert drawn == [False] * 10 + [i % 3 != 0 for i in range(10, 24)]


def test_reset_starts_a_new_window_and_new_noise():
    pol = _wrapped(steps=2)
    for _ in range(4):
        pol.act(_obs((0.5, 0.1)))
    first = [k.copy() for k in pol.policy.keys]
    pol.reset(jax.random.PRNGKey(0))
    assert pol.sampled_steps == 0 and (pol.act(_obs((0.5, 0.1))) == MODE).all()  # the window starts empty
    for _ in range(3):
        pol.act(_obs((0.5, 0.1)))
    assert [k.tolist() for k in pol.policy.keys[len(first):]] == [k.tolist() for k in first]  # same key, same noise
    pol.reset(jax.random.PRNGKey(1))
    for _ in range(4):
        pol.act(_obs((0.5, 0.1)))
    assert pol.policy.keys[-1].tolist() != first[-1].tolist()


def test_act_before_reset_is_an_error():
    pol = StallExploringPolicy(_Fake(), StallExplorationConfig(), TASK)
    with pytest.raises(RuntimeError, match="reset"):
        pol.act(_obs((0.5, 0.1)))


def test_the_scripted_pusher_cannot_explore():
    from pushjax.policy import load_policy

    with pytest.raises(TypeError, match="distribution"):
        StallExploringPolicy(load_policy("scripted", TASK), StallExplorationConfig(), TASK)


@pytest.mark.parametrize("kw", [{"steps": 0}, {"move_m": 0.0}, {"move_m": float("nan")}, {"temperature": -1.0},
                                {"progress_steps": -1}, {"progress_steps": True}, {"progress_m": 0.0},
                                {"progress_m": float("inf")}])
def test_bad_settings_are_config_errors(kw):
    with pytest.raises(ConfigError):
        StallExplorationConfig(**kw).validate()


@pytest.fixture(scope="module")
def ft30():
    from pushjax.policy import load_policy

    return load_policy(FT30)


def test_a_draw_at_a_tiny_temperature_is_the_mode_and_at_one_it_is_not(ft30):
    task = ft30.task
    obs = np.asarray(jax.random.uniform(jax.random.PRNGKey(3), (task.observation_size,), minval=-0.3, maxval=0.6))
    mode = ft30.act(obs)
    key = jax.random.PRNGKey(5)
    np.testing.assert_allclose(ft30.sample(obs, key, 1e-6), mode, atol=1e-5)
    draws = np.stack([ft30.sample(obs, jax.random.PRNGKey(k)) for k in range(20)])
    assert np.all(np.abs(draws) <= 1.0) and np.max(np.abs(draws - mode)) > 0.05
    np.testing.assert_array_equal(ft30.sample(obs, key), ft30.sample(obs, key))


def test_an_episode_on_c_mujoco_is_reset_with_its_key_and_samples_when_stalled(ft30):
    """A wrapped shipped policy whose mode is replaced by zero action: pusher and object at rest,
    so once the window is full the action is a draw (until a draw moves the pusher closer or
    the object); the episode's key seeds the draws."""
    from pushjax.config import EnvConfig
    from pushjax.evaluation.runner import MujocoRunner, mujoco_keys, run_mujoco_episode

    class _Still:
        name, task, checkpoint = ft30.name, ft30.task, ft30.checkpoint

        def act(self, obs, target_xy=None):
            return np.zeros(3)

        def sample(self, obs, key, temperature=1.0):
            return ft30.sample(obs, key, temperature)

    import dataclasses

    task = dataclasses.replace(ft30.task, max_steps=15)
    env = MujocoRunner().make_env(EnvConfig(task=task))
    pol = StallExploringPolicy(_Still(), StallExplorationConfig(steps=5), task)
    key = mujoco_keys(0, 1)[0]
    res, tr = run_mujoco_episode(env, pol, key, record=True)
    drawn = np.any(tr.actions != 0, axis=1)  # the mode is zero: a non-zero action is a draw
    assert res.sampled_steps == pol.sampled_steps == drawn.sum() > 0
    assert not drawn[:5].any() and drawn[5]  # the window fills, then the still pusher draws
    again = run_mujoco_episode(env, pol, key, record=True)[1]
    np.testing.assert_array_equal(again.actions, tr.actions)
    other = run_mujoco_episode(env, pol, mujoco_keys(0, 2)[1], record=True)[1]
    assert not np.any(other.actions[:5]) and not np.allclose(other.actions[5], tr.actions[5])


def test_the_mjx_runner_refuses_a_per_episode_policy():
    from pushjax.config import EnvConfig
    from pushjax.evaluation.runner import MjxRunner

    with pytest.raises(ValueError, match="C MuJoCo only"):
        MjxRunner("jax").run(StallExploringPolicy(_Fake(), StallExplorationConfig(), TASK), EnvConfig(), 0, 1)


def test_eval_explores_learned_policies_and_records_it(tmp_path, capsys):
    from pushjax.evaluation.cli import main

    js = tmp_path / "r.json"
    rc = main(["--compare", str(FT30), "scripted", "--object-xml", str(REPO / "mjcf/objects/eval_set/eval09_T.xml"),
               "--episodes", "2", "--explore-when-stalled", "--no-figures", "--quiet", "--json", str(js)])
    assert rc == 0, capsys.readouterr().err
    rep, out = json.loads(js.read_text()), capsys.readouterr().out
    assert rep["explore_when_stalled"] == {"steps": 5, "move_m": 0.002, "temperature": 1.0,
                                           "progress_steps": 5, "progress_m": 0.01}
    assert set(rep["methods"]) == {"contact_family_ft30+explore", "scripted"}
    explored = rep["methods"]["contact_family_ft30+explore"]["objects"]["eval09_T"]
    assert all(isinstance(e["sampled_steps"], int) for e in explored["per_episode"])
    assert explored["episodes_sampled"] == sum(e["sampled_steps"] > 0 for e in explored["per_episode"])
    assert "+explore: the action was drawn" in out


def test_eval_records_the_slow_progress_trigger_turned_off(tmp_path, capsys):
    from pushjax.evaluation.cli import main

    js = tmp_path / "r.json"
    assert main(["--checkpoint", str(FT30), "--objects", "block", "--episodes", "1", "--max-steps", "2",
                 "--explore-when-stalled", "--explore-progress-steps", "0", "--no-figures", "--quiet",
                 "--json", str(js)]) == 0, capsys.readouterr().err
    assert json.loads(js.read_text())["explore_when_stalled"]["progress_steps"] == 0


def test_eval_refuses_a_progress_window_without_exploration(capsys):
    from pushjax.evaluation.cli import main

    rc = main(["--checkpoint", str(FT30), "--objects", "block", "--explore-progress-steps", "5", "--episodes", "1"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "--explore-when-stalled" in err and len(err.splitlines()) == 1


def test_eval_refuses_exploration_without_a_learned_policy(capsys):
    from pushjax.evaluation.cli import main

    rc = main(["--policy", "scripted", "--objects", "block", "--explore-when-stalled", "--episodes", "1"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "scripted pusher has" in err and len(err.splitlines()) == 1


def test_exploration_keeps_the_policys_own_step_limit_in_the_report(tmp_path, capsys):
    from pushjax.evaluation.cli import main

    js = tmp_path / "r.json"
    assert main(["--checkpoint", str(FT30), "--objects", "block", "--episodes", "1", "--max-steps", "3",
                 "--explore-when-stalled", "--no-figures", "--quiet", "--json", str(js)]) == 0, capsys.readouterr().err
    rep = json.loads(js.read_text())
    assert rep["task"]["max_steps"] == 3 and rep["policy_max_steps"] == 100


def test_eval_refuses_exploration_on_mjx(capsys):
    from pushjax.evaluation.cli import main

    rc = main(["--checkpoint", str(FT30), "--explore-when-stalled", "--backend", "mjx", "--episodes", "1"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "--backend mujoco" in err and len(err.splitlines()) == 1


def test_the_robot_loop_resets_the_policy_with_its_seed():
    from pushjax.real.deploy import FixedRateClock, RunConfig, RunLog, run_loop
    from pushjax.real.pose_source import GroundTruthPoseSource
    from pushjax.real.sim_setup import make_sim_setup

    class _Recorder(_Fake):
        def reset(self, key):
            self.reset_key = np.asarray(key)

    setup = make_sim_setup("block", TASK, camera=False)
    try:
        setup.robot.reset_episode(jax.random.PRNGKey(0))
        clock = FixedRateClock(TASK.control_dt, realtime=False)
        pol = _Recorder()
        run_loop(setup.robot, GroundTruthPoseSource(setup.robot, clock.now), setup.controller, pol, TASK, clock,
                 RunConfig(max_ticks=3, policy_seed=7, policy_episode=2), RunLog(None, echo=False))
    finally:
        setup.close()
    assert pol.reset_key.tolist() == np.asarray(jax.random.fold_in(jax.random.PRNGKey(7), 2)).tolist()


def test_deploy_explores_with_a_learned_policy_and_records_it(tmp_path, capsys):
    from pushjax.real import cli as deploy_cli

    out = tmp_path / "run"
    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--fast", "--checkpoint", str(FT30),
                          "--explore-when-stalled", "--seed", "3", "--max-ticks", "8", "--out", str(out)])
    assert rc in (0, 1), capsys.readouterr().err  # 1: the time limit, not an error
    summary = json.loads((out / "summary.json").read_text())
    ticks = [json.loads(line) for line in (out / "ticks.jsonl").read_text().splitlines()]
    assert summary["explore_when_stalled"] is True and summary["seed"] == 3
    assert summary["stall_exploration"]["progress_steps"] == 5  # the slow-progress trigger is on
    assert summary["sampled_ticks"] == sum(t["sampled"] for t in ticks) and len(ticks) == summary["ticks"]


def test_deploy_refuses_exploration_for_the_scripted_pusher(tmp_path, capsys):
    from pushjax.real import cli as deploy_cli

    rc = deploy_cli.main(["run", "--robot", "sim", "--perception", "truth", "--fast", "--explore-when-stalled",
                          "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "scripted pusher has none" in err and len(err.splitlines()) == 1
