"""Training: a tiny run of the pushjax learner end to end, fixed vs learned alpha, resume
(bit-for-bit), CLI errors."""
import json
import math
import pathlib

import numpy as np
import pytest

from pushjax.config import EnvConfig, SACConfig, TaskConfig, TrainConfig

TINY_TASK = TaskConfig(max_steps=10)


def tiny(alpha, total_steps, epochs=1, **kw):
    return TrainConfig(env=EnvConfig(task=TINY_TASK), num_envs=4, total_steps=total_steps, epochs=epochs,
                       eval_episodes=2, seed=0, steps_per_call=5,
                       sac=SACConfig(batch_size=16, min_replay_size=16, hidden_sizes=(16, 16), alpha=alpha,
                                     replay_buffer_size=2000), **kw)


def saved_learner_state(checkpoint_dir):
    from pushjax.training import checkpoint as ckpt
    return ckpt.load_learner_state(checkpoint_dir)


@pytest.fixture(scope="module")
def fixed_run(tmp_path_factory):
    from pushjax.training import sac
    d = tmp_path_factory.mktemp("fixed")
    res = sac.train(tiny(0.2, 120, save_replay_buffer=True, keep_epochs=True), d, quiet=True)
    return d, res


def test_smoke_run_writes_a_loadable_checkpoint(fixed_run):
    from pushjax.policy import load_policy
    d, res = fixed_run
    assert res.env_steps >= 120 and (d / "metrics.jsonl").is_file()
    rec = json.loads((d / "metrics.jsonl").read_text().splitlines()[-1])
    assert 0.0 <= rec["success_rate"] <= 1.0 and rec["mean_episode_length"] > 0
    pol = load_policy(d / "final", TINY_TASK)
    a = pol.act(np.zeros(7, np.float32))
    assert a.shape == (3,) and np.all(np.abs(a) <= 1.0)


def test_keep_epochs_keeps_each_evaluated_policy(fixed_run):
    from pushjax.policy import load_policy
    from pushjax.training import checkpoint as ckpt
    d, res = fixed_run
    kept = sorted(p.name for p in (d / "epochs").iterdir())
    assert kept == [f"{r['epoch']:03d}" for r in res.records]  # the evaluation before training too
    for r in res.records:
        meta = ckpt.read_meta(d / "epochs" / f"{r['epoch']:03d}")
        assert meta["env_steps"] == r["env_steps"] and meta["success_rate"] == r["success_rate"]
    assert not (d / "epochs" / kept[-1] / ckpt.LEARNER).exists()  # policy-only
    last = load_policy(d / "epochs" / kept[-1], TINY_TASK).act(np.ones(7, np.float32))
    np.testing.assert_array_equal(last, load_policy(d / "last", TINY_TASK).act(np.ones(7, np.float32)))


def test_first_metrics_row_breaks_the_startup_down(fixed_run):
    d, res = fixed_run
    first = res.records[0]
    startup = first["startup_s"]
    assert list(startup) == ["setup", "environment", "compile", "first_evaluation"]
    assert all(v >= 0 for v in startup.values())
    assert startup["compile"] >= sum(first["compile_s"].values()) - 0.05  # the programs' own compile times
    assert sum(startup.values()) <= first["wall_s"] + 0.05  # the phases lie within the first row's wall time
    assert "startup_s" not in res.records[1]


def test_best_checkpoint_holds_the_best_evaluation(fixed_run):
    from pushjax.training import checkpoint as ckpt
    d, res = fixed_run
    meta = ckpt.read_meta(d / "best")
    trained = res.records[1:]  # the evaluation before training has no learner state to save
    best = max(r["success_rate"] for r in trained)
    first = next(r for r in trained if r["success_rate"] == best)
    assert meta["success_rate"] == best and meta["epoch"] == first["epoch"]


def test_fixed_alpha_stays_fixed(fixed_run):
    d, res = fixed_run
    state = saved_learner_state(d / "last")
    assert int(state["grad_steps"]) > 0
    assert float(np.exp(state["log_alpha"])) == pytest.approx(0.2, rel=1e-6)


def test_resume_continues_the_step_counter_and_auto_alpha_moves(fixed_run, tmp_path):
    from pushjax.training import checkpoint as ckpt
    from pushjax.training import sac
    d, res = fixed_run
    start = ckpt.read_meta(d / "last")["env_steps"]
    res2 = sac.train(tiny(None, 240, epochs=2), tmp_path, resume_dir=d, quiet=True)
    meta = ckpt.read_meta(tmp_path / "last")
    assert meta["env_steps"] > start and res2.env_steps > start
    steps = [r["env_steps"] for r in res2.records]
    assert steps[0] == start and res2.records[0].get("resumed")  # the restored policy's re-evaluation
    assert steps == sorted(steps)
    state = saved_learner_state(tmp_path / "last")
    assert not math.isclose(float(np.exp(state["log_alpha"])), 0.2, rel_tol=1e-6)  # learned alpha moved
    # Bit-for-bit: the restored policy's re-evaluation draws the same episodes (same epoch key) as
    # the evaluation it was saved after, so every figure must be identical.
    saved = res.records[-1]
    for k in ("mean_return", "final_distance_m", "success_rate", "mean_episode_length"):
        assert res2.records[0][k] == saved[k], k
    before = saved_learner_state(d / "last")
    assert int(state["grad_steps"]) > int(before["grad_steps"]) and int(state["env_steps"]) > int(before["env_steps"])


def test_learner_state_round_trips_bit_for_bit(fixed_run):
    """The saved state dict restored into the learner's template: every array identical, in
    value, dtype and shape, and the template's structure kept (policy, critics, targets,
    optimizer states, normalizer, counters, key)."""
    import flax.serialization
    import jax

    from pushjax.training import checkpoint as ckpt
    from pushjax.training.pushjax_sac import build_learner
    d, _ = fixed_run
    learner = build_learner(tiny(0.2, 120, save_replay_buffer=True), devices=1)
    template = learner.init(jax.random.PRNGKey(1))
    saved = ckpt.load_learner_state(d / "last")
    restored = ckpt.restore(template, saved)
    assert jax.tree.structure(restored) == jax.tree.structure(template)
    again = flax.serialization.to_state_dict(restored)
    flat_saved = dict(jax.tree_util.tree_leaves_with_path(saved))
    flat_again = dict(jax.tree_util.tree_leaves_with_path(again))
    assert flat_saved.keys() == flat_again.keys() and len(flat_saved) > 20
    for path, x in flat_saved.items():
        y = flat_again[path]
        assert np.asarray(x).dtype == np.asarray(y).dtype or np.ndim(x) == 0, path
        assert np.array_equal(np.asarray(x), np.asarray(y)), path


def test_replay_buffer_is_saved_with_terminations_and_truncations_told_apart(fixed_run):
    from pushjax.training import checkpoint as ckpt
    d, res = fixed_run
    buf = ckpt.load_replay_buffer(d / "last")
    size = int(np.asarray(buf["size"]).reshape(-1)[0])
    assert size == res.env_steps  # 120 transitions, every step of the 4 envs
    disc = np.asarray(buf["data"]["discount"]).reshape(-1)[:size]
    # 10-step episodes end by truncation (discount 1, bootstrapped) unless they end by a
    # termination (discount 0); with a random policy nearly all are truncations.
    assert set(np.unique(disc)) <= {0.0, 1.0} and disc.mean() > 0.9


@pytest.mark.parametrize("argv,msg", [
    (["--num-envs", "0"], "must be >= 1"),
    (["--reward", "shaped"], "invalid choice"),
    (["--alpha", "lots"], "--alpha takes a number"),
])
def test_invalid_options_give_one_line_errors(capsys, argv, msg):
    import train
    with pytest.raises(SystemExit) as e:
        train.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err


def test_a_negative_family_seed_is_a_one_line_error(capsys):
    import train
    with pytest.raises(SystemExit) as e:
        train.main(["--object-family", "train", "--family-seed", "-1"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "argument --family-seed: must be in [0, 4294967295]" in err and "Traceback" not in err


def test_family_options_without_a_family_are_refused(capsys):
    import train
    assert train.main(["--family-count", "20", "--print-config"]) == 2
    err = capsys.readouterr().err.strip()
    assert "give it too, or drop them" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("kind", ["file", "other files", "under a file"])
def test_an_out_that_cannot_be_a_run_directory_is_refused(capsys, tmp_path, kind):
    import train
    (tmp_path / "notes.txt").write_text("mine")
    out = {"file": tmp_path / "notes.txt", "other files": tmp_path,
           "under a file": tmp_path / "notes.txt" / "run"}[kind]
    assert train.main(["--preset", "smoke", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --out") and len(err.splitlines()) == 1 and "Traceback" not in err
    assert (tmp_path / "notes.txt").read_text() == "mine" and not (tmp_path / "config.json").exists()


def test_an_out_holding_another_runs_kept_epochs_is_refused(capsys, tmp_path):
    import train
    (tmp_path / "epochs" / "007").mkdir(parents=True)  # left from a run whose last/ was deleted
    assert train.main(["--preset", "smoke", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "kept epochs" in err and len(err.splitlines()) == 1 and not (tmp_path / "config.json").exists()


def test_resume_of_a_checkpoint_names_its_run_directory(capsys, tmp_path):
    import train
    ckpt = tmp_path / "run" / "last"
    ckpt.mkdir(parents=True)
    (ckpt / "checkpoint.json").write_text("{}")
    assert train.main(["--resume", str(ckpt)]) == 2
    err = capsys.readouterr().err.strip()
    assert f"--resume {tmp_path / 'run'}" in err and len(err.splitlines()) == 1


def test_unreadable_resume_directory(capsys, tmp_path):
    import train
    assert train.main(["--resume", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such run directory" in err[0]


def test_out_directory_with_a_killed_runs_log_is_not_appended_to(capsys, tmp_path):
    import train
    log = tmp_path / "metrics.jsonl"
    log.write_text('{"epoch": 0}\n')  # a run killed before its first checkpoint
    assert train.main(["--preset", "smoke", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "stopped before its first checkpoint" in err[-1] and "Traceback" not in "".join(err)
    assert log.read_text() == '{"epoch": 0}\n'


def test_checkpoint_with_another_observation_size_is_rejected(fixed_run):
    from pushjax.policy import load_policy
    from pushjax.training.checkpoint import CheckpointError
    d, _ = fixed_run
    with pytest.raises(CheckpointError, match="observations of size 7"):
        load_policy(d / "final", TaskConfig(randomize_target=True))


def test_checkpoint_with_the_same_size_but_other_observations_is_rejected():
    """Nine values are either the target or the object's yaw appended to Eq. 4: a random-target
    policy must not be fed cos/sin of the yaw as its target."""
    import pathlib

    from pushjax.policy import load_policy
    from pushjax.training.checkpoint import CheckpointError
    ckpt = pathlib.Path(__file__).resolve().parent.parent / "checkpoints" / "contact_random_target"
    load_policy(ckpt, TaskConfig(randomize_target=True))  # its own observation: accepted
    with pytest.raises(CheckpointError, match=r"expects the observation \[d1, .*tx, ty\].*cos_psi, sin_psi"):
        load_policy(ckpt, TaskConfig(observe_object_yaw=True))


def test_task_options_and_presets_reach_the_config():
    import train

    cfg = train.build_config(train.parser().parse_args(["--success-bonus", "25", "--max-steps", "80",
                                                        "--success-margin", "0.005"]))
    assert cfg.env.task.success_bonus == 25.0 and cfg.env.task.max_steps == 80
    assert cfg.env.task.success_margin_m == 0.005
    arm = train.build_config(train.parser().parse_args(["--servo-profile", "velocity_acceleration",
                                                        "--pusher-height", "0.01"]))
    assert (arm.env.task.servo_profile, arm.env.task.pusher_height_m) == ("velocity_acceleration", 0.01)
    paper = train.build_config(train.parser().parse_args(["--preset", "paper"]))
    assert paper.env.task.success_bonus == 0.0  # the paper has no success reward
    assert paper.env.task.success_margin_m == 0.0  # nor a tighter training radius
    default = train.build_config(train.parser().parse_args([]))
    assert default == train.build_config(train.parser().parse_args(["--preset", train.DEFAULT_PRESET]))
    fast = train.build_config(train.parser().parse_args(["--preset", "fast", "--num-envs", "128"])).validate()
    assert fast.num_envs == 128  # the command line overrides the preset
    assert fast.sac.grad_updates_per_step == 32 and fast.env.task.progress_shaping_per_m == 30.0
    assert fast.sac.n_step == 3 and paper.sac.n_step == 1  # the paper: one-step SAC
    brax = train.build_config(train.parser().parse_args(["--algo", "brax"])).validate()
    assert brax.sac.n_step == 1  # Brax has no n-step: the preset's gives way, no error
    yaw = train.build_config(train.parser().parse_args(["--observe-object-yaw", "--randomize-target"]))
    assert yaw.env.task.observe_object_yaw and yaw.env.task.observation_size == 11
    assert not default.env.task.observe_object_yaw  # the paper's observation by default
    shape = train.build_config(train.parser().parse_args(["--observe-object-shape", "8", "--observe-object-yaw"]))
    assert shape.env.task.observe_object_shape == 8 and shape.env.task.observation_size == 17
    assert default.env.task.observe_object_shape == 0
    fam = train.build_config(train.parser().parse_args(["--object-family", "train", "--family-seed", "26"]))
    assert (fam.env.family_seed, default.env.family_seed) == (26, 0)
    explicit = train.build_config(train.parser().parse_args(["--n-step", "2"]))
    assert explicit.sac.n_step == 2


def test_critic_layer_norm_option_adds_layer_norm_to_the_critics_only():
    import jax

    import train
    from pushjax.training.networks import make_networks

    cfg = train.build_config(train.parser().parse_args(["--critic-layer-norm", "--hidden", "8,8"]))
    assert cfg.sac.critic_layer_norm
    assert not train.build_config(train.parser().parse_args(["--preset", "paper"])).sac.critic_layer_norm
    nets = make_networks(cfg.sac, 7, 3)
    def names(params):
        return {jax.tree_util.keystr(path) for path, _ in jax.tree_util.tree_leaves_with_path(params)}

    q_names = names(nets.q_network.init(jax.random.PRNGKey(0)))
    pi_names = names(nets.policy_network.init(jax.random.PRNGKey(0)))
    assert any("LayerNorm_1" in n for n in q_names)
    assert not any("LayerNorm" in n for n in pi_names)  # shipped policies load unchanged


def test_training_compile_cache_is_gpu_only_and_can_be_turned_off(tmp_path, monkeypatch):
    import jax

    from pushjax.compile_cache import enable_compile_cache

    monkeypatch.setenv("PUSHJAX_JAX_CACHE", str(tmp_path / "xla"))
    assert enable_compile_cache(disabled=True) is None
    if jax.default_backend() == "cpu":
        assert enable_compile_cache(cpu=False) is None
        assert not (tmp_path / "xla").exists()
    monkeypatch.setenv("PUSHJAX_JAX_CACHE", "0")
    assert enable_compile_cache() is None


def test_resume_may_extend_steps_and_epochs_but_not_change_the_run():
    import train
    from pushjax.config import ConfigError

    cfg = TrainConfig(total_steps=1000, epochs=2)
    longer = train.extend_for_resume(cfg, train.parser().parse_args(["--resume", "x", "--total-steps", "3000",
                                                                     "--epochs", "6"]))
    assert (longer.total_steps, longer.epochs, longer.sac) == (3000, 6, cfg.sac)
    with pytest.raises(ConfigError, match="--batch-size"):
        train.extend_for_resume(cfg, train.parser().parse_args(["--resume", "x", "--batch-size", "64"]))


def test_algo_brax_still_trains_with_a_fixed_alpha(tmp_path):
    """Brax's own sac.train behind --algo brax: trains, checkpoints its learner state in the same
    msgpack format, and keeps alpha fixed through brax_hooks."""
    from pushjax.policy import load_policy
    from pushjax.training import sac
    res = sac.train(tiny(0.2, 120, algo="brax"), tmp_path, quiet=True)
    assert res.env_steps >= 120 and len(res.records) == 2
    state = saved_learner_state(tmp_path / "last")
    assert float(np.exp(np.asarray(state["alpha_params"]))) == pytest.approx(0.2, rel=1e-6)
    assert load_policy(tmp_path / "final", TINY_TASK).act(np.zeros(7, np.float32)).shape == (3,)
    startup = res.records[0]["startup_s"]  # Brax's startup breakdown, first row only
    assert list(startup) == ["setup", "environment", "compile_and_first_evaluation"]
    assert all(v >= 0 for v in startup.values()) and "startup_s" not in res.records[1]


def test_scripted_exploration_drives_the_training_episodes_to_the_target(tmp_path):
    """demo_fraction 1, no noise: every training environment runs the scripted pusher, whose
    episodes reach the target (the pusher alone: ~0.95-1.00 on the block); the evaluation still
    runs the (untrained) actor."""
    import dataclasses

    from pushjax.training import sac
    cfg = dataclasses.replace(tiny(0.2, 4 * 80), steps_per_call=10)
    cfg = dataclasses.replace(cfg, env=EnvConfig(task=TaskConfig(max_steps=80)),
                              sac=dataclasses.replace(cfg.sac, demo_fraction=1.0, demo_noise=0.0))
    res = sac.train(cfg, tmp_path, quiet=True)
    last = res.records[-1]
    assert last["train_episodes"] >= 4 and last["train_success_rate"] >= 0.75
    assert last["success_rate"] <= 0.5  # an actor trained on 320 steps does not push yet


def test_init_from_starts_a_new_run_with_the_sources_networks(fixed_run, tmp_path):
    """--init-from: a new run at step 0 whose actor and critics are the source's (and, with
    --bc-weight, whose anchor is the source's policy). 8 env steps
    stay below min_replay (16): no gradient update, so the networks must be unchanged."""
    from pushjax.training import sac
    d, _ = fixed_run
    import dataclasses
    cfg = tiny(0.2, 8, init_from=str(d / "last"))
    cfg = dataclasses.replace(cfg, sac=dataclasses.replace(cfg.sac, bc_weight=1.0))
    res = sac.train(cfg, tmp_path, quiet=True)
    src, got = saved_learner_state(d / "last"), saved_learner_state(tmp_path / "last")
    assert int(src["grad_steps"]) > 0  # the source trained: a fresh seed-0 init would differ from it
    assert res.records[0]["env_steps"] == 0 and int(got["env_steps"]) == 8 and int(got["grad_steps"]) == 0
    for part in ("policy_params", "q_params", "target_q_params"):
        a, b = jax_leaves(src[part]), jax_leaves(got[part])
        assert len(a) == len(b) > 0
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    for x, y in zip(jax_leaves((src["normalizer"], src["policy_params"])), jax_leaves(got["anchor"])):
        np.testing.assert_array_equal(x, y)   # --bc-weight's anchor: the source's normalizer and policy
    warm = json.loads((tmp_path / "config.json").read_text())["warm_start"]
    assert warm["path"] == str(d / "last") and warm["carries"] == "learner" and warm["env_steps"] >= 120


def jax_leaves(tree):
    import jax
    return jax.tree.leaves(tree)


def test_an_unknown_object_is_refused_by_the_dry_run_too(capsys):
    import train
    assert train.main(["--object", "nosuch", "--print-config"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--object nosuch: neither a built-in object" in err and len(err.splitlines()) == 1


def test_a_run_directory_in_use_is_refused(tmp_path):
    """Two processes training into one directory (a --resume of a run still training) would
    interleave checkpoints and metrics: the second one is refused, naming the first's pid."""
    import os

    from pushjax.config import ConfigError
    from pushjax.training.sac import lock_run_dir
    held = lock_run_dir(tmp_path)
    if held is None:
        pytest.skip("no flock here")
    with pytest.raises(ConfigError, match=f"in use by another training process \\(pid {os.getpid()}\\)"):
        lock_run_dir(tmp_path)
    held.close()
    lock_run_dir(tmp_path).close()      # free again once the holder is gone


def test_a_filesystem_without_locks_trains_unlocked(tmp_path, monkeypatch, capsys):
    """NFS without lockd / Lustre without flock answer ENOLCK: that is no other trainer."""
    import errno
    import fcntl

    from pushjax.training.sac import lock_run_dir

    def no_locks(*a):
        raise OSError(errno.ENOLCK, "No locks available")
    monkeypatch.setattr(fcntl, "flock", no_locks)
    assert lock_run_dir(tmp_path) is None
    assert "training without the lock" in capsys.readouterr().err


def test_object_yaw_range_sets_the_training_starts(capsys):
    import train
    assert train.main(["--object-yaw-range", "-3.1416", "3.1416", "--print-config"]) == 0
    cfg = json.loads(capsys.readouterr().out)
    assert cfg["env"]["randomization"]["object_yaw_range_rad"] == [-3.1416, 3.1416]


@pytest.mark.parametrize("bad", [["1", "0"], ["0", "nan"], ["-4", "4"]])
def test_a_bad_object_yaw_range_is_one_line(capsys, bad):
    import train
    assert train.main(["--object-yaw-range", *bad, "--print-config"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--object-yaw-range" in err and len(err.splitlines()) == 1


def test_actor_delay_and_bc_weight_reach_the_config_and_a_bad_delay_is_one_line(capsys):
    import train
    assert train.main(["--actor-delay", "30000", "--print-config"]) == 0
    assert json.loads(capsys.readouterr().out)["sac"]["actor_delay_steps"] == 30000
    anyyaw = str(pathlib.Path(__file__).resolve().parent.parent / "checkpoints" / "contact_family_anyyaw")
    assert train.main(["--bc-weight", "10", "--init-from", anyyaw,
                       "--randomize-target", "--observe-object-yaw", "--print-config"]) == 0
    assert json.loads(capsys.readouterr().out)["sac"]["bc_weight"] == 10.0
    assert train.main(["--actor-delay", "3000000000", "--total-steps", "1000", "--print-config"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--actor-delay" in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_a_family_on_mjx_jax_gets_a_note_and_other_runs_none():
    import dataclasses

    from pushjax.training.cli import family_backend_note
    family = TrainConfig(env=EnvConfig(object_family="train", family_count=30))
    assert "--impl warp" in family_backend_note(family, "jax")
    assert family_backend_note(family, "warp") is None
    assert family_backend_note(TrainConfig(), "jax") is None
    one = dataclasses.replace(family, env=dataclasses.replace(family.env, family_count=1))
    assert family_backend_note(one, "jax") is None
    on_jax = dataclasses.replace(family, env=dataclasses.replace(family.env, impl="jax"))
    assert "--impl warp" in family_backend_note(on_jax)   # the backend resolved from the config


def test_reach_shaping_reaches_the_task_and_a_negative_one_is_one_line(capsys):
    import train
    assert train.main(["--reach-shaping", "20", "--print-config"]) == 0
    assert json.loads(capsys.readouterr().out)["env"]["task"]["reach_shaping_per_m"] == 20.0
    assert train.main(["--reach-shaping", "-1", "--print-config"]) == 2
    err = capsys.readouterr().err.strip()
    assert "reach shaping" in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_pusher_start_anywhere_reaches_the_training_randomization(capsys):
    import train
    assert train.main(["--pusher-start-anywhere", "0.5", "--print-config"]) == 0
    cfg = json.loads(capsys.readouterr().out)
    assert cfg["env"]["randomization"]["pusher_start_anywhere_fraction"] == 0.5


def test_a_bad_pusher_start_fraction_is_one_line(capsys):
    import train
    assert train.main(["--pusher-start-anywhere", "2", "--print-config"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--pusher-start-anywhere takes the fraction" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("margin", ["-0.001", "nan", "0.02"])
def test_a_bad_success_margin_is_one_line(margin):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "train.py", "--success-margin", margin, "--print-config"],
                       cwd=pathlib.Path(__file__).resolve().parent.parent, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert "--success-margin" in r.stderr.strip().splitlines()[-1]
