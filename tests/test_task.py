"""Observation and reward on hand-built states, through real C MuJoCo contact sensors."""
import math

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from pushjax import contact, task
from pushjax.config import ConfigError, TaskConfig

TARGET = np.array([0.5, -0.1])


def view(pusher_xy=(0.5, 0.3), obj_xy=(0.5, 0.15), yaw=0.0, reading=None):
    return task.TaskView(np.asarray(pusher_xy, float), np.asarray(yaw, float), np.asarray(obj_xy, float),
                         TARGET, reading or contact.no_contact(np))


def test_observation_is_eq4_in_order():
    obs = task.observe(view((0.5, 0.3), (0.48, 0.15), 0.2), TaskConfig(), np)
    d1, d2, theta, px, py, ex, ey = obs
    assert obs.shape == (7,)
    assert d1 == pytest.approx(math.hypot(0.02, 0.15)) and d2 == pytest.approx(math.hypot(0.02, 0.25))
    assert (theta, px, py, ex, ey) == pytest.approx((0.2, 0.48, 0.15, 0.5, 0.3))


def test_randomized_target_is_appended():
    obs = task.observe(view(), TaskConfig(randomize_target=True), np)
    assert obs.shape == (9,) and tuple(obs[7:]) == pytest.approx(tuple(TARGET))


def test_object_yaw_is_appended_last_as_cos_and_sin():
    v = view()._replace(object_yaw=np.asarray(2.5))
    obs = task.observe(v, TaskConfig(randomize_target=True, observe_object_yaw=True), np)
    assert obs.shape == (11,) == (TaskConfig(randomize_target=True, observe_object_yaw=True).observation_size,)
    assert tuple(obs[7:9]) == pytest.approx(tuple(TARGET))
    assert tuple(obs[9:]) == pytest.approx((math.cos(2.5), math.sin(2.5)))
    assert task.observation_names(TaskConfig(observe_object_yaw=True))[-2:] == ("cos_psi", "sin_psi")
    assert task.observe(v, TaskConfig(), np).shape == (7,)  # the paper's observation ignores it


def test_view_reads_the_objects_yaw_from_c_mujoco(c_env):
    c_env.reset(jax.random.PRNGKey(0))
    a = c_env.core.ids.object_qpos_adr
    for yaw in (-2.8, -0.4, 0.0, 1.2, 3.0):
        c_env.data.qpos[a + 3:a + 7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        mujoco.mj_forward(c_env.model, c_env.data)
        assert float(c_env.view().object_yaw) == pytest.approx(yaw, abs=1e-9)


def sensor_reading(point_xy, normal_xy, fn=5.0, ft2=0.0):
    """Contact-sensor data of one pusher/object contact (slot layout of pushjax.scene)."""
    slot = np.zeros(13)
    n = np.array([*normal_xy, 0.0])
    slot[:4] = [1, fn, 0.0, ft2]
    slot[4:7] = [*point_xy, 0.02]
    slot[7:10] = n
    slot[10:13] = [0, 0, 1]           # tangent: vertical; bitangent = n x t lies in the table plane
    data = np.zeros(4 * 13)
    data[:13] = slot
    return contact.decode(data, [0], np)


@pytest.mark.parametrize("offset,expect_d3", [(0.0, 0.0), (0.01, 0.01)])
def test_push_through_centre_toward_target(offset, expect_d3):
    # Block centre (0.5, 0.15), target (0.5, -0.1): pushing its +y face along -y.
    v = view((0.5 + offset, 0.19), (0.5, 0.15), reading=sensor_reading((0.5 + offset, 0.175), (0.0, -1.0)))
    g = task.contact_geometry(v, TaskConfig(), np)
    assert bool(g.in_contact)
    assert g.theta == pytest.approx(0.0, abs=1e-6)
    assert g.d3 == pytest.approx(expect_d3, abs=1e-6)
    r = task.contact_reward_terms(v, v, g, TaskConfig(), np)
    assert sum(r.values()) == pytest.approx(-30 * expect_d3)


def test_friction_turns_the_force_direction():
    # Friction along the bitangent (n x t = (-1, 0, 0) here) tilts the total force: theta = atan(ft/fn).
    v = view((0.5, 0.19), (0.5, 0.15), reading=sensor_reading((0.5, 0.175), (0.0, -1.0), fn=4.0, ft2=-1.0))
    g = task.contact_geometry(v, TaskConfig(), np)
    assert g.theta == pytest.approx(math.atan2(1.0, 4.0), abs=1e-6)


def test_pushing_away_from_target_gives_theta_pi():
    v = view((0.5, 0.11), (0.5, 0.15), reading=sensor_reading((0.5, 0.125), (0.0, 1.0)))
    g = task.contact_geometry(v, TaskConfig(), np)
    assert bool(g.in_contact) and g.theta == pytest.approx(math.pi, abs=1e-6)


def test_real_contact_sensor_reads_the_push(c_env):
    """The pusher pressed 2 mm into the block's +y face in C MuJoCo: sensed as contact with
    a force into the block (-y); friction of the static solve tilts it somewhat."""
    import jax
    env = c_env
    m, d, ids = env.model, env.data, env.core.ids
    env.reset(jax.random.PRNGKey(0))
    a = ids.object_qpos_adr
    d.qpos[a:a + 7] = [0.5, 0.15, env.core.rest_height, 1, 0, 0, 0]
    d.qpos[ids.arm_qpos_adr] = np.asarray(env._start_q(jnp.asarray([0.5, 0.187], jnp.float32)))
    d.qvel[:] = 0
    mujoco.mj_forward(m, d)
    v = env.view()
    g = task.contact_geometry(v, TaskConfig(), np)
    assert bool(g.in_contact) and v.contact.force[1] < -1.0 and g.theta < 0.6


def test_reach_term_when_not_in_contact():
    v = view((0.5, 0.3), (0.5, 0.15))
    g = task.contact_geometry(v, TaskConfig(), np)
    r = task.contact_reward_terms(v, v, g, TaskConfig(), np)
    assert not g.in_contact
    assert r["reach"] == pytest.approx(math.exp(-0.15) - 2) and r["push_angle"] == 0 and r["push_lever"] == 0


def test_baseline_sign():
    before = view((0.5, 0.3), (0.5, 0.15))
    closer = view((0.5, 0.29), (0.5, 0.14))
    g = task.contact_geometry(closer, TaskConfig(), np)
    assert sum(task.baseline_reward_terms(closer, before, g, TaskConfig(), np).values()) == 1.0
    still = sum(task.baseline_reward_terms(before, before, g, TaskConfig(), np).values())
    assert -2 < still < -1


def test_numpy_and_jax_agree_on_the_reward():
    v = view((0.51, 0.19), (0.5, 0.15), reading=sensor_reading((0.51, 0.175), (0.1, -1.0), ft2=-0.5))
    vj = task.TaskView(*(jnp.asarray(x) for x in v[:4]), contact.ContactReading(*(jnp.asarray(x) for x in v.contact)))
    rn = task.evaluate_step(v, v, TaskConfig(), np).reward
    rj = task.evaluate_step(vj, vj, TaskConfig(), jnp).reward
    assert float(rj) == pytest.approx(float(rn), abs=1e-4)


def test_termination_causes():
    cfg = TaskConfig()
    assert bool(task.outcome(view(obj_xy=(0.5, -0.09)), cfg, np).success)
    out = task.outcome(view(obj_xy=(0.9, 0.1)), cfg, np)
    assert bool(out.failure) and not bool(out.success)
    assert task.terminal_terms(out, cfg, np)["failure"] == cfg.failure_penalty
    inside = task.outcome(view(), cfg, np)
    assert not bool(inside.failure) and not bool(inside.success)


def test_action_is_scaled_and_clipped_to_workspace():
    cfg = TaskConfig()
    t = task.ee_target(view((0.5, 0.3)), np.array([1.0, -1.0, 0.5]), cfg, np)
    assert tuple(t) == pytest.approx((0.5 + cfg.max_dxy_m, 0.3 - cfg.max_dxy_m, 0.5 * cfg.max_dyaw_rad))
    t = task.ee_target(view((0.695, 0.3)), np.array([5.0, 0, 0]), cfg, np)
    assert t[0] == pytest.approx(cfg.ee_x_range_m[1])


def test_c_mujoco_baseline_reward_sees_progress():
    """Regression: the previous step's view must not alias MjData (Eq. 7's 'closer' test)."""
    import dataclasses
    import jax
    from pushjax.config import EnvConfig
    from pushjax.mujoco_env import MujocoPushEnv
    from pushjax.scripted import scripted_action
    cfg = EnvConfig(task=dataclasses.replace(TaskConfig(), reward="baseline"))
    env = MujocoPushEnv(cfg)
    obs, progress = env.reset(jax.random.PRNGKey(0)), 0.0
    for _ in range(60):
        obs, done, info = env.step(scripted_action(obs, np.asarray(cfg.task.target_xy_m), cfg.task, np))
        progress += info.terms["progress"]
        if done:
            break
    assert progress >= 5


def test_progress_shaping_is_potential_based():
    cfg = TaskConfig(progress_shaping_per_m=30.0, shaping_discount=0.99)
    before, after = view(obj_xy=(0.5, 0.15)), view(obj_xy=(0.5, 0.14))   # d2 0.25 -> 0.24
    terms = task.evaluate_step(after, before, cfg, np).terms
    assert terms["shaping"] == pytest.approx(30.0 * (0.25 - 0.99 * 0.24))
    # At a termination the next potential is zero: success 1.5 cm from the target.
    done = task.evaluate_step(view(obj_xy=(0.5, -0.085)), view(obj_xy=(0.5, -0.07)), cfg, np).terms
    assert done["shaping"] == pytest.approx(30.0 * 0.03)
    assert "shaping" not in task.evaluate_step(after, before, TaskConfig(), np).terms  # paper: off


def test_reach_shaping_is_potential_based_on_the_pusher_object_distance():
    cfg = TaskConfig(reach_shaping_per_m=20.0, shaping_discount=0.99)
    before, after = view(pusher_xy=(0.5, 0.30)), view(pusher_xy=(0.5, 0.28))   # d1 0.15 -> 0.13
    terms = task.evaluate_step(after, before, cfg, np).terms
    assert terms["reach_shaping"] == pytest.approx(20.0 * (0.15 - 0.99 * 0.13))
    assert "shaping" not in terms                                            # progress shaping stays off
    away = task.evaluate_step(before, after, cfg, np).terms["reach_shaping"]    # moving off costs
    assert away == pytest.approx(20.0 * (0.13 - 0.99 * 0.15)) and away < 0
    # At a termination the next potential is zero: success (object 1.5 cm from the target).
    done = task.evaluate_step(view((0.5, -0.04), (0.5, -0.085)), view((0.5, -0.03), (0.5, -0.07)), cfg, np).terms
    assert done["reach_shaping"] == pytest.approx(20.0 * 0.04)
    assert "reach_shaping" not in task.evaluate_step(after, before, TaskConfig(), np).terms  # paper: off


def test_both_shapings_add_up_and_a_failure_zeroes_the_next_potentials():
    cfg = TaskConfig(progress_shaping_per_m=100.0, reach_shaping_per_m=20.0, shaping_discount=0.99)
    before, after = view((0.5, 0.30), (0.5, 0.15)), view((0.5, 0.27), (0.5, 0.14))   # d1 .15 -> .13, d2 .25 -> .24
    r = task.evaluate_step(after, before, cfg, np)
    assert r.terms["shaping"] == pytest.approx(100.0 * (0.25 - 0.99 * 0.24))
    assert r.terms["reach_shaping"] == pytest.approx(20.0 * (0.15 - 0.99 * 0.13))
    assert float(r.reward) == pytest.approx(sum(float(v) for v in r.terms.values()))
    # The object leaves the workspace (x < 0.3): a failure, so both next potentials are zero.
    gone = task.evaluate_step(view((0.31, 0.15), (0.28, 0.15)), view((0.33, 0.15), (0.30, 0.15)), cfg, np)
    assert bool(gone.outcome.failure)
    assert gone.terms["reach_shaping"] == pytest.approx(20.0 * 0.03)
    assert gone.terms["shaping"] == pytest.approx(100.0 * float(np.hypot(0.2, 0.25)))


def test_reach_shaping_also_needs_the_sac_discount():
    from pushjax.config import ConfigError, EnvConfig, SACConfig, TrainConfig

    with pytest.raises(ConfigError, match="discount"):
        TrainConfig(env=EnvConfig(task=TaskConfig(reach_shaping_per_m=10.0, shaping_discount=0.9)),
                    sac=SACConfig(discount=0.99)).validate()


@pytest.mark.parametrize("k", [-1.0, float("inf"), float("nan")])
def test_a_bad_reach_shaping_is_refused(k):
    from pushjax.config import ConfigError

    with pytest.raises(ConfigError, match="reach shaping"):
        TaskConfig(reach_shaping_per_m=k).validate()


def test_shaping_discount_must_match_sac():
    from pushjax.config import ConfigError, EnvConfig, SACConfig, TrainConfig

    task_cfg = TaskConfig(progress_shaping_per_m=30.0, shaping_discount=0.9)
    with pytest.raises(ConfigError, match="discount"):
        TrainConfig(env=EnvConfig(task=task_cfg), sac=SACConfig(discount=0.99)).validate()


@pytest.mark.parametrize("offset,expect", [(0.0, 0.0), (0.02, -0.6), (0.05, -1.0)])
def test_contact_floor_raises_only_bad_contacts(offset, expect):
    """A floor of -1 lifts a long-lever push (-30 * 5 cm = -1.5) to -1 and leaves better ones."""
    cfg = TaskConfig(contact_reward_floor=-1.0)
    v = view((0.5 + offset, 0.19), (0.5, 0.15), reading=sensor_reading((0.5 + offset, 0.175), (0.0, -1.0)))
    r = task.contact_reward_terms(v, v, task.contact_geometry(v, cfg, np), cfg, np)
    assert sum(r.values()) == pytest.approx(expect, abs=1e-6)
    assert r["push_lever"] == pytest.approx(-30 * offset, abs=1e-6)


def test_contact_floor_leaves_the_reach_branch():
    cfg = TaskConfig(contact_reward_floor=-1.0)
    v = view((0.5, 0.3), (0.5, 0.15))
    r = task.contact_reward_terms(v, v, task.contact_geometry(v, cfg, np), cfg, np)
    assert r["contact_floor"] == 0 and sum(r.values()) == pytest.approx(math.exp(-0.15) - 2)


def test_a_success_margin_ends_episodes_only_inside_the_tighter_radius():
    # 1.8 cm from the target (0.5, -0.1): a success at the paper's 2 cm, not with a 5 mm margin
    v = view(obj_xy=(0.5, -0.082))
    assert bool(task.outcome(v, TaskConfig(), np).success)
    tight = TaskConfig(success_margin_m=0.005)
    assert not bool(task.outcome(v, tight, np).success)
    assert bool(task.outcome(view(obj_xy=(0.5, -0.086)), tight, np).success)  # 1.4 cm


@pytest.mark.parametrize("margin", [-0.001, 0.02, 0.03, float("nan")])
def test_a_bad_success_margin_is_refused(margin):
    with pytest.raises(ConfigError, match="success_margin_m"):
        TaskConfig(success_margin_m=margin).validate()


def test_for_evaluation_removes_only_the_success_margin():
    t = TaskConfig(success_margin_m=0.005, max_steps=80, randomize_target=True)
    assert t.for_evaluation() == TaskConfig(max_steps=80, randomize_target=True)
