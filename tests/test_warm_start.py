"""--init-from (pushjax.training.warm_start): which networks a new run takes from a checkpoint,
and one-line errors for a checkpoint that does not fit. No physics: the toy learner of
test_learner."""
import dataclasses
import pathlib

import jax
import numpy as np
import pytest

from pushjax.config import ConfigError, SACConfig, TaskConfig, TrainConfig
from pushjax.training import checkpoint as ckpt
from pushjax.training import learner as lrn
from pushjax.training import warm_start


def toy(cfg: TrainConfig) -> lrn.Learner:
    return lrn.Learner(cfg, None, obs_size=2, action_size=3, plan=lrn.layout(cfg, 1))


CFG = TrainConfig(num_envs=4, sac=SACConfig(batch_size=8, hidden_sizes=(8, 8), alpha=0.2,
                                            replay_buffer_size=64, min_replay_size=8))


def tree_equal(a, b) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))


@pytest.fixture()
def source(tmp_path):
    """A checkpoint of a toy learner whose networks differ from a fresh one's (other key, a
    moved log-alpha and normalizer); (directory with learner state, policy-only directory, state)."""
    s = toy(CFG).init(jax.random.PRNGKey(7))
    moved_mean = jax.tree.map(lambda m: m + 1.0, s.normalizer.mean)
    s = s.replace(log_alpha=s.log_alpha + 1.0, normalizer=s.normalizer.replace(mean=moved_mean))
    s = jax.device_get(s)
    with_learner = ckpt.save(tmp_path / "last", CFG, lrn.policy_params(s), env_steps=1000, epoch=3,
                             learner_state=s)
    policy_only = ckpt.save(tmp_path / "best", CFG, lrn.policy_params(s), env_steps=1000, epoch=3)
    return with_learner, policy_only, s


def test_a_learner_checkpoint_gives_actor_critics_and_normalizer_but_not_counters(source):
    d, _, src = source
    fresh = jax.device_get(toy(CFG).init(jax.random.PRNGKey(0)))
    got = warm_start.apply(fresh, d, learn_alpha=False)
    for field in ("policy_params", "q_params", "target_q_params", "normalizer"):
        assert tree_equal(getattr(got, field), getattr(src, field)), field
        assert not tree_equal(getattr(got, field), getattr(fresh, field)), field
    for field in ("policy_opt", "q_opt", "env_steps", "grad_steps", "key", "log_alpha"):  # this run's own
        assert tree_equal(getattr(got, field), getattr(fresh, field)), field


def test_alpha_carries_over_only_when_both_runs_learn_it(tmp_path, source):
    d_fixed, _, src = source
    fresh = jax.device_get(toy(CFG).init(jax.random.PRNGKey(0)))
    assert float(warm_start.apply(fresh, d_fixed, learn_alpha=True).log_alpha) == float(fresh.log_alpha)
    auto = dataclasses.replace(CFG, sac=dataclasses.replace(CFG.sac, alpha=None))
    d_auto = ckpt.save(tmp_path / "auto", auto, lrn.policy_params(src), env_steps=1, epoch=1, learner_state=src)
    assert float(warm_start.apply(fresh, d_auto, learn_alpha=True).log_alpha) == pytest.approx(float(src.log_alpha))
    assert float(warm_start.apply(fresh, d_auto, learn_alpha=False).log_alpha) == float(fresh.log_alpha)


def test_a_policy_only_checkpoint_gives_the_actor_and_normalizer_and_fresh_critics(source):
    _, d, src = source
    fresh = jax.device_get(toy(CFG).init(jax.random.PRNGKey(0)))
    got = warm_start.apply(fresh, d, learn_alpha=False)
    assert tree_equal(got.policy_params, src.policy_params) and tree_equal(got.normalizer, src.normalizer)
    assert tree_equal(got.q_params, fresh.q_params) and tree_equal(got.target_q_params, fresh.target_q_params)


def test_check_says_what_the_checkpoint_holds(source):
    with_learner, policy_only, _ = source
    assert warm_start.check(CFG, with_learner) == warm_start.LEARNER
    assert warm_start.check(CFG, policy_only) == warm_start.POLICY


def with_task(cfg, **task):
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, task=TaskConfig(**task)))


def test_optimizer_settings_may_differ(source):
    """Only the networks are read: a source trained with Adam fine-tunes with AdamW."""
    d, _, src = source
    cfg = dataclasses.replace(CFG, sac=dataclasses.replace(CFG.sac, weight_decay=1e-4))
    fresh = jax.device_get(toy(cfg).init(jax.random.PRNGKey(0)))
    got = warm_start.apply(fresh, d, learn_alpha=False)
    assert tree_equal(got.policy_params, src.policy_params) and tree_equal(got.policy_opt, fresh.policy_opt)


def test_a_brax_checkpoint_gives_its_policy(tmp_path, source):
    """--algo brax saves Brax's own training state as the learner state: only its policy fits."""
    _, _, src = source
    brax_cfg = dataclasses.replace(CFG, algo="brax")
    d = ckpt.save(tmp_path / "brax", brax_cfg, lrn.policy_params(src), env_steps=1, epoch=1,
                  learner_state={"normalizer_params": {}, "policy_params": {}})
    assert warm_start.check(CFG, d) == warm_start.POLICY
    fresh = jax.device_get(toy(CFG).init(jax.random.PRNGKey(0)))
    got = warm_start.apply(fresh, d, learn_alpha=False)
    assert tree_equal(got.policy_params, src.policy_params) and tree_equal(got.q_params, fresh.q_params)


def test_the_observation_layout_must_match_not_only_its_size(tmp_path, source):
    """A random target and the object's yaw both add two terms: same size, other meaning."""
    _, _, src = source
    d = ckpt.save(tmp_path / "rt", with_task(CFG, randomize_target=True), lrn.policy_params(src), env_steps=1,
                  epoch=1)
    with pytest.raises(ConfigError, match="observation .*--observe-object-yaw, --randomize-target"):
        warm_start.check(with_task(CFG, observe_object_yaw=True), d)


def test_a_run_directory_instead_of_its_checkpoint_gets_a_hint(source):
    d, _, _ = source
    with pytest.raises(ConfigError, match="pass RUN/last or RUN/best"):
        warm_start.check(CFG, d.parent)


@pytest.mark.parametrize("change, words", [
    (lambda c: with_task(c, randomize_target=True), ("observation", "--randomize-target")),
    (lambda c: dataclasses.replace(c, sac=dataclasses.replace(c.sac, hidden_sizes=(16, 16))), ("--hidden",)),
    (lambda c: dataclasses.replace(c, sac=dataclasses.replace(c.sac, critic_layer_norm=True)),
     ("--critic-layer-norm",)),
])
def test_a_checkpoint_that_does_not_fit_is_a_one_line_error(source, change, words):
    d, _, _ = source
    with pytest.raises(ConfigError) as exc:
        warm_start.check(change(CFG), d)
    msg = str(exc.value)
    assert "\n" not in msg and str(d) in msg and all(w in msg for w in words)


def test_a_policy_only_source_may_differ_in_critic_layer_norm(source):
    _, policy_only, _ = source
    cfg = dataclasses.replace(CFG, sac=dataclasses.replace(CFG.sac, critic_layer_norm=True))
    assert warm_start.check(cfg, policy_only) == warm_start.POLICY  # its critics start fresh anyway


def test_a_missing_checkpoint_is_a_one_line_error(tmp_path):
    with pytest.raises(ConfigError, match="--init-from: checkpoint .* does not exist"):
        warm_start.check(CFG, tmp_path / "nowhere")


def test_brax_has_no_warm_start(source):
    d, _, _ = source
    with pytest.raises(ConfigError, match="--init-from"):
        dataclasses.replace(CFG, algo="brax", init_from=str(d)).validate()


def test_train_refuses_an_unfit_checkpoint_before_building_anything(capsys, tmp_path, source):
    import train
    d, _, _ = source
    out = tmp_path / "run"
    assert train.main(["--preset", "smoke", "--randomize-target", "--init-from", str(d), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "observation" in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_resume_refuses_init_from(capsys, tmp_path, source):
    import train
    d, _, _ = source
    assert train.main(["--resume", str(d.parent), "--init-from", str(d)]) == 2  # d.parent holds last/
    assert "drop --init-from" in capsys.readouterr().err


def test_a_checkpoint_whose_config_is_malformed_is_a_one_line_error(tmp_path):
    """A sub-configuration that is not a mapping (hand-edited or truncated metadata) is a
    CheckpointError / ConfigError, not an AttributeError deep in loading."""
    import json
    import shutil

    from pushjax.policy import load_policy
    from pushjax.training.checkpoint import CheckpointError
    d = tmp_path / "ckpt"
    shutil.copytree(pathlib.Path(__file__).resolve().parent.parent / "checkpoints" / "contact", d)
    meta = json.loads((d / "checkpoint.json").read_text())
    meta["config"]["env"]["task"] = "x"
    (d / "checkpoint.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="configuration does not parse"):
        load_policy(d, TaskConfig())
    with pytest.raises(ConfigError, match="configuration does not parse"):
        warm_start.check(TrainConfig(), d)


def test_a_fine_tune_on_another_arm_or_height_is_noted():
    """Every checkpoint before 2026-12-18 was trained on the per-joint arm at 1.5 cm; a fine-tune
    of one on today's defaults learns on the synchronized arm: said in one line, not refused."""
    repo = pathlib.Path(__file__).resolve().parent.parent
    old = repo / "checkpoints" / "contact_family_anywhere_ft2"
    src = ckpt.load(old).config
    same = dataclasses.replace(src, init_from=str(old))
    assert warm_start.arm_note(same, old) is None
    moved = dataclasses.replace(same, env=dataclasses.replace(
        src.env, task=dataclasses.replace(src.env.task, servo_profile="synchronized", pusher_height_m=0.008)))
    note = warm_start.arm_note(moved, old)
    assert note.startswith("note: --init-from") and "velocity_acceleration -> synchronized" in note
    assert "0.015 -> 0.008 m" in note and len(note.splitlines()) == 1
