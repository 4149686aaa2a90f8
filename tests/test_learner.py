"""The pushjax SAC learner's pieces, without physics: updates on a toy problem, alpha fixed or
learned, the replay ring, the wrapper's final observation, and option checks."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pushjax.config import ConfigError, SACConfig, TrainConfig
from pushjax.training import learner as lrn
from pushjax.training import replay

A_STAR = np.array([0.5, -0.3, 0.2], np.float32)  # the toy bandit's best action


def toy_learner(alpha=0.01, **sac):
    cfg = TrainConfig(num_envs=4, sac=SACConfig(batch_size=64, hidden_sizes=(32, 32), alpha=alpha,
                                                replay_buffer_size=4096, min_replay_size=64, **sac))
    return lrn.Learner(cfg, None, obs_size=2, action_size=3, plan=lrn.layout(cfg, 1))


def bandit_buffer(n=2048, seed=0):
    """One-step episodes (discount 0): reward = -|a - A_STAR|^2, whatever the observation."""
    rng = np.random.default_rng(seed)
    obs = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    act = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
    rew = -np.sum((act - A_STAR) ** 2, axis=1).astype(np.float32)
    buf = replay.init(n, 2, 3)
    return replay.insert(buf, replay.Transition(obs, act, rew, np.zeros(n, np.float32), obs, np.ones(n, np.float32)))


def run_updates(learner, state, buf, n):
    def many(s, key):
        def body(s, k):
            k1, k2 = jax.random.split(k)
            return learner.update(s, replay.sample(buf, k1, 64), k2)
        return jax.lax.scan(body, s, jax.random.split(key, n))
    fn = jax.pmap(many, axis_name=lrn.AXIS)
    s, losses = fn(lrn.replicate(state, 1), jax.random.split(jax.random.PRNGKey(1), 1))
    return lrn.unreplicate(s), np.asarray(losses[0])


@pytest.fixture(scope="module")
def trained_toy():
    learner = toy_learner()
    s0 = learner.init(jax.random.PRNGKey(0))
    s, losses = run_updates(learner, s0, bandit_buffer(), 2000)
    return learner, s0, s, losses


def test_updates_fit_the_critic_and_move_the_actor_to_the_best_action(trained_toy):
    learner, s0, s, losses = trained_toy
    critic = losses[:, 0]
    assert critic[-50:].mean() < 0.2 * critic[:50].mean()
    dp = learner.nets.policy_network.apply(s.normalizer, s.policy_params, jnp.zeros((1, 2)))
    mode = np.asarray(learner.dist.mode(dp))[0]
    start = np.asarray(learner.dist.mode(learner.nets.policy_network.apply(s0.normalizer, s0.policy_params,
                                                                          jnp.zeros((1, 2)))))[0]
    # The stochastic actor's objective shrinks its mode toward 0 while its spread is still wide, so
    # the test asks for the direction and for most of the way, not for A_STAR itself.
    cos = mode @ A_STAR / (np.linalg.norm(mode) * np.linalg.norm(A_STAR))
    assert cos > 0.97 and np.linalg.norm(mode - A_STAR) < 0.7 * np.linalg.norm(start - A_STAR)
    assert int(s.grad_steps) == 2000


def test_fixed_alpha_stays_fixed(trained_toy):
    _, s0, s, losses = trained_toy
    assert float(s.log_alpha) == float(s0.log_alpha) == pytest.approx(np.log(0.01))
    assert np.allclose(losses[:, 2], 0.01)


def test_learned_alpha_starts_at_alpha_init_and_moves():
    learner = toy_learner(alpha=None, alpha_init=0.5)
    s0 = learner.init(jax.random.PRNGKey(0))
    assert float(jnp.exp(s0.log_alpha)) == pytest.approx(0.5)
    s, _ = run_updates(learner, s0, bandit_buffer(), 50)
    assert abs(float(jnp.exp(s.log_alpha)) - 0.5) > 1e-3


def test_target_network_follows_by_polyak_averaging(trained_toy):
    _, s0, s, _ = trained_toy
    a = jax.tree.leaves(s.target_q_params)[0]
    q, q0 = jax.tree.leaves(s.q_params)[0], jax.tree.leaves(s0.q_params)[0]
    # 2000 updates at tau 0.005: the target has moved from the start toward the critic, not onto it.
    assert 0 < float(jnp.abs(a - q0).max()) and float(jnp.abs(a - q).max()) > 0


def test_weight_decay_selects_adamw():
    plain, decayed = toy_learner(), toy_learner(weight_decay=0.1)
    s_p, s_d = plain.init(jax.random.PRNGKey(0)), decayed.init(jax.random.PRNGKey(0))
    buf = bandit_buffer()
    (p1, _), (d1, _) = run_updates(plain, s_p, buf, 5), run_updates(decayed, s_d, buf, 5)
    diff = [float(jnp.abs(x - y).max()) for x, y in zip(jax.tree.leaves(p1.q_params), jax.tree.leaves(d1.q_params))]
    assert max(diff) > 0  # the decay changed the updates


def test_actor_delay_trains_only_the_critics_until_its_env_step():
    learner = toy_learner(actor_delay_steps=1000)
    s0 = learner.init(jax.random.PRNGKey(0))
    buf = bandit_buffer()
    held, _ = run_updates(learner, s0, buf, 20)            # env_steps 0 < 1000: the actor waits
    for a, b in zip(jax.tree.leaves((held.policy_params, held.policy_opt)),
                    jax.tree.leaves((s0.policy_params, s0.policy_opt))):
        np.testing.assert_array_equal(a, b)   # Adam's moments and count wait too
    assert max(float(jnp.abs(a - b).max()) for a, b in zip(jax.tree.leaves(held.q_params),
                                                           jax.tree.leaves(s0.q_params))) > 0
    auto = toy_learner(alpha=None, actor_delay_steps=1000)
    a0 = auto.init(jax.random.PRNGKey(0))
    assert float(run_updates(auto, a0, buf, 20)[0].log_alpha) == float(a0.log_alpha)  # a learned alpha waits
    moved, _ = run_updates(learner, s0.replace(env_steps=jnp.asarray(1000, jnp.int32)), buf, 20)
    assert max(float(jnp.abs(a - b).max()) for a, b in zip(jax.tree.leaves(moved.policy_params),
                                                           jax.tree.leaves(s0.policy_params))) > 0


def _demo(learner, obs, steps, training):
    """``learner._demo_actions`` on one device (it reads the device's index, as in the program)."""
    s = learner.init(jax.random.PRNGKey(0)).replace(env_steps=jnp.asarray(steps, jnp.int32))
    zeros = jnp.zeros((obs.shape[0], 3))
    fn = jax.pmap(lambda s, o: learner._demo_actions(s, o, zeros, jnp.asarray(training), s.key), axis_name=lrn.AXIS)
    return np.asarray(fn(lrn.replicate(s, 1), obs[None])[0])


@pytest.mark.parametrize("randomize_target", [False, True])
def test_scripted_exploration_acts_in_its_share_of_the_environments_while_training(randomize_target):
    import dataclasses

    from pushjax.config import EnvConfig, TaskConfig
    from pushjax.scripted import scripted_action
    task = TaskConfig(randomize_target=randomize_target)
    cfg = TrainConfig(num_envs=4, env=EnvConfig(task=task),
                      sac=SACConfig(hidden_sizes=(8,), demo_fraction=0.5, demo_noise=0.0, demo_steps=100))
    learner = lrn.Learner(cfg, None, obs_size=task.observation_size, action_size=3, plan=lrn.layout(cfg, 1))
    assert learner.demo_envs == 2
    few = dataclasses.replace(cfg.sac, demo_fraction=0.1)  # 0.4 of an env: still one, not none
    assert lrn.Learner(dataclasses.replace(cfg, sac=few), None, obs_size=task.observation_size, action_size=3,
                       plan=lrn.layout(cfg, 1)).demo_envs == 1
    rng = np.random.default_rng(0)
    obs = rng.uniform(-0.3, 0.6, (4, task.observation_size)).astype(np.float32)
    target = (lambda o: o[7:9]) if randomize_target else (lambda o: np.asarray(task.target_xy_m, np.float32))
    got = _demo(learner, obs, steps=50, training=True)
    for e in range(2):  # the first half: the scripted pusher toward each one's target
        np.testing.assert_allclose(got[e], scripted_action(obs[e], target(obs[e]), task, np), atol=1e-5)
        assert np.any(got[e] != 0)
    np.testing.assert_array_equal(got[2:], 0.0)                          # the others: their own actions
    np.testing.assert_array_equal(_demo(learner, obs, 50, training=False), 0.0)   # evaluation: the actor
    np.testing.assert_array_equal(_demo(learner, obs, 100, training=True), 0.0)   # after demo_steps
    noisy = lrn.Learner(dataclasses.replace(cfg, sac=dataclasses.replace(cfg.sac, demo_noise=0.3)), None,
                        obs_size=task.observation_size, action_size=3, plan=lrn.layout(cfg, 1))
    n = _demo(noisy, obs, 50, True)
    assert 0.01 < np.abs(n[:2] - got[:2]).mean() < 0.5 and np.all(np.abs(n) <= 1.0)


def test_replay_ring_wraps_and_samples_only_filled_rows():
    buf = replay.init(8, 1, 1)
    for i in range(3):  # 12 rows into 8: rows 0-3 overwritten by the third insert
        x = np.full((4, 1), i, np.float32)
        buf = replay.insert(buf, replay.Transition(x, x, x[:, 0], x[:, 0], x, x[:, 0]))
    assert int(buf.size) == 8 and int(buf.insert_at) == 4
    assert np.asarray(buf.data.reward).tolist() == [2, 2, 2, 2, 1, 1, 1, 1]
    one = replay.insert(replay.init(8, 1, 1), replay.Transition(*(np.ones((4, 1), np.float32),) * 2,
                                                              np.ones(4, np.float32), np.ones(4, np.float32),
                                                              np.ones((4, 1), np.float32), np.ones(4, np.float32)))
    drawn = replay.sample(one, jax.random.PRNGKey(0), 256)
    assert np.all(np.asarray(drawn.reward) == 1)  # never the 4 empty rows
    assert replay.ring_capacity(1000, 64) == 960 and replay.ring_capacity(10, 64) == 64


def _chain_buffer(steps, n_envs, ends=(), terminations=()):
    """``steps`` inserts of ``n_envs`` environments: reward = 10 * step + env, next_obs = the
    same, ``last`` at the (step, env) pairs in ``ends``, discount 0 at those in ``terminations``."""
    buf = replay.init(steps * n_envs, 1, 1)
    for t in range(steps):
        r = np.array([10.0 * t + e for e in range(n_envs)], np.float32)
        last = np.array([1.0 if (t, e) in ends or (t, e) in terminations else 0.0 for e in range(n_envs)], np.float32)
        disc = np.array([0.0 if (t, e) in terminations else 1.0 for e in range(n_envs)], np.float32)
        buf = replay.insert(buf, replay.Transition(r[:, None], r[:, None], r, disc, r[:, None], last))
    return buf


def _by_first_reward(tr):
    """{first step's reward (obs): (n-step reward, discount, next_obs)} of a sampled batch."""
    return {float(o): (float(r), float(d), float(n)) for o, r, d, n in
            zip(np.asarray(tr.obs)[:, 0], np.asarray(tr.reward), np.asarray(tr.discount), np.asarray(tr.next_obs)[:, 0])}


def test_n_step_returns_sum_one_environments_rewards_and_bootstrap_after_n():
    g = 0.5
    buf = _chain_buffer(steps=4, n_envs=2)
    got = _by_first_reward(replay.sample_n_step(buf, jax.random.PRNGKey(0), 256, n_step=3, stride=2, gamma=g))
    # rows of steps 0 and 1 only (steps 2, 3 lack two successors); env 1's chain: 1, 11, 21
    assert set(got) == {0.0, 1.0, 10.0, 11.0}
    assert got[1.0] == pytest.approx((1 + g * 11 + g * g * 21, g * g, 21.0))
    assert got[10.0] == pytest.approx((10 + g * 20 + g * g * 30, g * g, 30.0))


def test_n_step_stops_at_an_episode_end():
    g = 0.5
    # env 0 truncated at step 1 (bootstrap from its final obs), env 1 terminated at step 1 (no bootstrap)
    buf = _chain_buffer(steps=4, n_envs=2, ends={(1, 0)}, terminations={(1, 1)})
    got = _by_first_reward(replay.sample_n_step(buf, jax.random.PRNGKey(1), 256, n_step=3, stride=2, gamma=g))
    assert got[0.0] == pytest.approx((0 + g * 10, g * 1.0, 10.0))      # truncated: 2 steps, then V(final obs)
    assert got[1.0] == pytest.approx((1 + g * 11, 0.0, 11.0))          # terminated: 2 steps, no bootstrap
    assert got[11.0] == pytest.approx((11.0, 0.0, 11.0))
    assert got[10.0] == pytest.approx((10.0, 1.0, 10.0))


def test_n_step_in_a_wrapped_ring_follows_the_insertion_order():
    buf = replay.init(8, 1, 1)  # 4 steps of 2 envs; 6 inserts: steps 2-5 remain, step 2 oldest
    for t in range(6):
        r = np.array([10.0 * t, 10.0 * t + 1], np.float32)
        buf = replay.insert(buf, replay.Transition(r[:, None], r[:, None], r, np.ones(2, np.float32), r[:, None],
                                                   np.zeros(2, np.float32)))
    got = _by_first_reward(replay.sample_n_step(buf, jax.random.PRNGKey(3), 256, n_step=2, stride=2, gamma=1.0))
    assert set(got) == {20.0, 21.0, 30.0, 31.0, 40.0, 41.0}
    assert got[41.0] == pytest.approx((41 + 51, 1.0, 51.0))


def test_the_learner_draws_n_step_minibatches():
    learner = toy_learner(n_step=3)
    buf = _chain_buffer(steps=32, n_envs=4)
    tr = learner._sample(buf, jax.random.PRNGKey(0))
    assert tr.reward.shape == (64,) and float(np.min(np.asarray(tr.discount))) == pytest.approx(0.99 ** 2)


def test_one_step_n_step_sampling_is_plain_sampling():
    buf = _chain_buffer(steps=3, n_envs=2, ends={(1, 0)}, terminations={(2, 1)})
    a = replay.sample_n_step(buf, jax.random.PRNGKey(2), 64, n_step=1, stride=2, gamma=0.9)
    b = replay.sample(buf, jax.random.PRNGKey(2), 64)
    for x, y in zip(a, b):
        assert np.array_equal(np.asarray(x), np.asarray(y))


def test_n_step_raises_the_prefill_to_n_steps():
    small = TrainConfig(num_envs=64, sac=SACConfig(n_step=3, min_replay_size=100))
    assert lrn.layout(small, 1).min_replay_per_device == 3 * 64
    assert lrn.layout(small, 2).min_replay_per_device == 3 * 32           # per device
    big = TrainConfig(num_envs=64, sac=SACConfig(n_step=3, min_replay_size=5000))
    assert lrn.layout(big, 1).min_replay_per_device == 5000


@pytest.mark.parametrize("sac", [SACConfig(replay_buffer_size=1000, min_replay_size=1000, n_step=1),  # ring 768
                                 SACConfig(replay_buffer_size=2048, min_replay_size=100, n_step=10)])  # 2560
def test_a_prefill_the_buffer_cannot_hold_is_refused(sac):
    """Updates wait for min_replay_per_device rows of a ring that holds capacity_per_device:
    a larger prefill would train to the end without a single update."""
    with pytest.raises(ConfigError, match="learning would never start"):
        lrn.layout(TrainConfig(num_envs=256, sac=sac), 1)


class _CountingEnv:
    """A Brax-like env whose observation is the step count (for the wrappers)."""

    observation_size, action_size = 1, 1

    def reset(self, rng):
        from brax.envs.base import State
        z = jnp.zeros(())
        info = {"rng": rng, "target": jnp.zeros(2), "mass": z, "friction": z, "servo_pos": jnp.zeros(7),
                "servo_vel": jnp.zeros(7), "slot": jnp.zeros((), jnp.int32), "steps": z}
        return State(pipeline_state=jnp.zeros(1), obs=jnp.zeros(1), reward=z, done=z, metrics={}, info=info)

    def step(self, state, action):
        t = state.pipeline_state + 1
        return state.replace(pipeline_state=t, obs=t, reward=jnp.zeros(()), done=jnp.zeros(()))


def test_wrapper_keeps_the_true_last_observation_of_a_truncated_episode():
    from brax.envs.base import Env
    from pushjax.wrappers import wrap_for_training

    class CountingEnv(_CountingEnv, Env):
        backend = "test"

    env = wrap_for_training(CountingEnv(), episode_length=3)
    s = env.reset(jax.random.split(jax.random.PRNGKey(0), 2))
    for _ in range(3):
        s = env.step(s, jnp.zeros((2, 1)))
    assert np.asarray(s.info["truncation"]).tolist() == [1, 1]
    assert np.asarray(s.obs)[:, 0].tolist() == [0, 0]          # the fresh episode's first observation
    assert np.asarray(s.info["final_obs"])[:, 0].tolist() == [3, 3]  # what the learner bootstraps from


@pytest.mark.parametrize("change,msg", [
    (dict(sac=SACConfig(batch_size=512, replay_buffer_size=256, min_replay_size=100)), "larger than --buffer-size"),
    (dict(algo="brax", sac=SACConfig(weight_decay=0.1)), "--algo brax has no --weight-decay"),
    (dict(algo="brax", save_replay_buffer=True), "--save-replay-buffer"),
    (dict(algo="sgd"), "unknown --algo"),
    (dict(sac=SACConfig(alpha_init=0.0)), "--alpha-init"),
    (dict(sac=SACConfig(n_step=101)), r"--n-step must be in \[1, --max-steps = 100\]"),
    (dict(sac=SACConfig(discount=1.5)), r"--discount and --tau must be in \(0, 1\]"),
    (dict(sac=SACConfig(learning_rate=float("nan"))), "--learning-rate must be a finite number"),
    (dict(sac=SACConfig(alpha=float("nan"))), "--alpha must be a finite number"),
    (dict(algo="brax", sac=SACConfig(demo_fraction=0.1)), "--algo brax has no --demo-fraction"),
    (dict(sac=SACConfig(demo_fraction=1.5)), "--demo-fraction must be in"),
    (dict(sac=SACConfig(actor_delay_steps=-1)), "--actor-delay must be >= 0"),
    (dict(total_steps=1000, epochs=1, sac=SACConfig(actor_delay_steps=1000)), "the actor would never train"),
    (dict(sac=SACConfig(demo_steps=2**31)), "below 2\\*\\*31"),
    (dict(algo="brax", sac=SACConfig(actor_delay_steps=100)), "--algo brax has no --actor-delay"),
    (dict(sac=SACConfig(bc_weight=1.0)), "--bc-weight anchors the actor to an --init-from"),
    (dict(init_from="x", sac=SACConfig(bc_weight=-1.0)), "--bc-weight must be a finite number >= 0"),
    (dict(algo="brax", init_from="x", sac=SACConfig(bc_weight=1.0)), "--algo brax has no --init-from, --bc-weight"),
])
def test_incompatible_options_are_one_line_errors(change, msg):
    with pytest.raises(ConfigError, match=msg):
        TrainConfig(**change).validate()


def test_layout_splits_over_devices_and_names_what_does_not_divide():
    cfg = TrainConfig(num_envs=64, total_steps=64_000, epochs=10, eval_episodes=50, steps_per_call=20,
                      sac=SACConfig(batch_size=100))
    plan = lrn.layout(cfg, 2)
    assert (plan.envs_per_device, plan.batch_per_device, plan.eval_batches) == (32, 50, 1)
    assert plan.calls_per_epoch * plan.steps_per_call * 64 >= 6400 and plan.eval_calls == 5
    with pytest.raises(ConfigError, match=r"--batch-size \(100\) must be a multiple"):
        lrn.layout(cfg, 8)  # 64 envs split over 8 devices, a batch of 100 does not
    with pytest.raises(ConfigError, match=r"--num-envs \(64\) must be a multiple"):
        lrn.layout(cfg, 3)
    with pytest.raises(ConfigError, match="--min-replay"):
        lrn.layout(TrainConfig(sac=SACConfig(min_replay_size=10_000, replay_buffer_size=5000)), 1)


def test_paper_preset_is_update_to_data_one():
    import train
    cfg = train.build_config(train.parser().parse_args(["--preset", "paper"]))
    assert cfg.sac.grad_updates_per_step == cfg.num_envs == 64 and cfg.sac.batch_size == 100
    assert cfg.env.task.progress_shaping_per_m == 0 and cfg.env.task.success_bonus == 0
    assert cfg.total_steps == 3_000_000 and cfg.sac.alpha == 0.2



def test_a_restored_buffer_ends_every_environments_newest_episode_and_loads_old_saves():
    import flax.serialization

    from pushjax.training import checkpoint as ckpt
    buf = _chain_buffer(steps=3, n_envs=2)  # 6 rows, full ring, insert_at 0: the newest rows are 4, 5
    two = jax.tree.map(lambda x: np.stack([np.asarray(x)] * 2), buf)  # two devices
    saved = flax.serialization.to_state_dict(two)
    del saved["data"]["last"]  # as saved before the column existed
    template = jax.tree.map(np.zeros_like, two)
    out = replay.restore_state(template, saved, envs_per_device=2, restore=ckpt.restore)
    assert np.asarray(out.data.last).tolist() == [[0, 0, 0, 0, 1, 1]] * 2
    assert np.array_equal(np.asarray(out.data.reward), np.asarray(two.data.reward))


def _mode(learner, s, obs):
    return np.asarray(learner.dist.mode(learner.nets.policy_network.apply(s.normalizer, s.policy_params, obs)))


def test_bc_weight_holds_the_actor_at_its_anchor_while_plain_sac_moves_it():
    buf, obs = bandit_buffer(), jnp.zeros((1, 2))
    plain, anchored = toy_learner(), toy_learner(bc_weight=100.0)
    s0 = anchored.init(jax.random.PRNGKey(0))
    assert s0.anchor is not None and plain.init(jax.random.PRNGKey(0)).anchor is None
    # the live normalizer moves on in training; the anchor keeps the source's own
    from brax.training.acme import running_statistics
    shifted = jnp.asarray(np.random.default_rng(1).normal([0.8, -0.8], 0.3, (256, 2)), jnp.float32)
    s0 = s0.replace(normalizer=running_statistics.update(s0.normalizer, shifted))
    anchor_norm, anchor_policy = s0.anchor
    start = np.asarray(anchored.dist.mode(anchored.nets.policy_network.apply(anchor_norm, anchor_policy, obs)))
    assert np.linalg.norm(_mode(anchored, s0, obs) - start) > 0.05   # the shift shows at obs
    free, _ = run_updates(plain, s0.replace(anchor=None), buf, 300)
    held, _ = run_updates(anchored, s0, buf, 300)
    moved_free = np.linalg.norm(_mode(plain, free, obs) - start)
    moved_held = np.linalg.norm(_mode(anchored, held, obs) - start)
    assert moved_free > 0.2 and moved_held < 0.25 * moved_free
    for a, b in zip(jax.tree.leaves(held.anchor), jax.tree.leaves(s0.anchor)):
        np.testing.assert_array_equal(a, b)   # the anchor itself never trains


def test_a_learner_state_saved_before_the_anchor_existed_still_restores():
    import flax.serialization

    learner = toy_learner()
    s0 = learner.init(jax.random.PRNGKey(0))
    old = flax.serialization.to_state_dict(s0)
    del old["anchor"]
    back = lrn.restore_state(s0, old)
    np.testing.assert_array_equal(jax.tree.leaves(back.q_params)[0], jax.tree.leaves(s0.q_params)[0])
