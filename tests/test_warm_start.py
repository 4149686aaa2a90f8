"""--init-from (pushjax.training.warm_start): which networks a new run takes from a checkpoint,
and one-line errors for a checkpoint that does not fit. No physics: the toy learner of
test_learner."""
import dataclasses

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
    s = s.replace(log_alpha=s.log_alpha + 1.0, normalizer=s.normalizer.replace(mean=jax.tree.map(lambda m: m + 1.0, s.normalizer.mean)))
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


def test_a_run_that_learns_alpha_starts_from_the_sources_alpha(source):
    d, _, src = source
    fresh = jax.device_get(toy(CFG).init(jax.random.PRNGKey(0)))
    assert float(warm_start.apply(fresh, d, learn_alpha=True).log_alpha) == pytest.approx(float(src.log_alpha))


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


@pytest.mark.parametrize("change, words", [
    (lambda c: dataclasses.replace(c, env=dataclasses.replace(c.env, task=TaskConfig(randomize_target=True))),
     ("observation size", "--randomize-target")),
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
    assert len(err) == 1 and "observation size" in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_resume_refuses_init_from(capsys, tmp_path, source):
    import train
    d, _, _ = source
    assert train.main(["--resume", str(tmp_path), "--init-from", str(d)]) == 2
    assert "--init-from" in capsys.readouterr().err
