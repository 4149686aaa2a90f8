"""Does the simulated arm do what it is told? Cartesian tracking trials on C MuJoCo and MJX.

A trial starts at rest at the converged IK posture of the previous goal, streams pusher
commands toward its goal ``(x, y, yaw)`` at the policy's rate limits (``task.max_dxy_m`` and
``task.max_dyaw_rad`` per 50 ms tick), then holds the goal for ``hold_ticks``. Every tick
runs exactly what the environments run: the JAX IK from the measured joints
(``TaskModel.joint_targets``), the joint motion generator per substep
(``TaskModel.servo_substep``) and the physics. Goals cover the workspace at pusher height
with yaws 0, +-0.75 and +-1.5 rad, so small and large yaw steps both occur.

Measured per trial: the settled error at the end of the hold (xy mm, yaw deg), the settling
time (from the tick the command reaches the goal until the error stays within the
tolerance), the height error on the way (|TCP z - task.pusher_height_m|, worst substep of each
tick: the pusher must stay at its height while it moves, or it would push higher or lower, or
dip into the table that it does not collide with), substeps with any arm actuator at its force
limit, and "limit flips": substeps where an actuator's force went from one force limit to the
opposite one (the chatter).
Units in names: m, mm, rad, deg, s.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from pushjax import servo

YAWS_RAD = (0.0, 0.75, -0.75, 1.5, -1.5)
X_RANGE_M = (0.35, 0.65)
Y_RANGE_M = (-0.25, 0.35)
PARK_OBJECT_XYZ_M = (-0.6, 0.0, 0.05)   # the object is parked behind the robot, out of reach
TOL_MM = 1.0
TOL_DEG = 0.5


class Trials(NamedTuple):
    goals: np.ndarray        # (n, 3) x m, y m, yaw rad (relative to the neutral yaw)
    q_start: np.ndarray      # (n, 7) rad, at rest
    commands: np.ndarray     # (T, n, 3) pusher command per tick
    arrive_tick: np.ndarray  # (n,) first tick whose command equals the goal
    hold_ticks: int


class TrialLog(NamedTuple):
    err_mm: np.ndarray       # (T, n) xy error to the goal after each tick
    err_deg: np.ndarray      # (T, n) yaw error to the goal after each tick
    sat_substeps: np.ndarray  # (n,) substeps with an arm actuator at its force limit
    limit_flips: np.ndarray  # (n,) actuator force limit -> opposite limit, one substep apart
    max_vel_ratio: np.ndarray  # (n,) max |qdot| / Franka's joint velocity limit
    err_z_mm: np.ndarray     # (T, n) worst |TCP z - pusher height| over each tick's substeps


def make_trials(core, n: int = 100, seed: int = 0, hold_ticks: int = 20) -> Trials:
    """``n`` goals and their start postures and command streams (deterministic in ``seed``)."""
    t = core.task_cfg
    rng = np.random.default_rng(seed)
    goals = np.array([(rng.uniform(*X_RANGE_M), rng.uniform(*Y_RANGE_M), YAWS_RAD[i % len(YAWS_RAD)])
                      for i in range(n)])
    solve = jax.jit(lambda p, yaw: core.kin.solve(jnp.asarray(core.q_home), p, yaw, jnp.asarray(core.q_home),
                                                  iterations=100))
    starts = np.vstack([[*t.pusher_start_xy_m, 0.0], goals[:-1]])
    q_start = np.array([np.asarray(solve(jnp.array([x, y, t.pusher_height_m]), yaw + t.neutral_yaw_rad))
                        for x, y, yaw in starts])
    paths = []
    for s, g in zip(starts, goals):
        c, path = s.copy(), []
        while True:
            dxy = g[:2] - c[:2]
            nd = np.linalg.norm(dxy)
            c[:2] += dxy * min(1.0, t.max_dxy_m / max(nd, 1e-12))
            c[2] += np.clip(g[2] - c[2], -t.max_dyaw_rad, t.max_dyaw_rad)
            path.append(c.copy())
            if np.allclose(c, g, atol=1e-12, rtol=0):
                break
        paths.append(path)
    arrive = np.array([len(p) - 1 for p in paths])
    T = int(arrive.max()) + 1 + hold_ticks
    commands = np.array([[p[min(k, len(p) - 1)] for p in paths] for k in range(T)])
    return Trials(goals, q_start, commands, arrive, hold_ticks)


def _park_object(core, qpos, xp):
    a = core.ids.object_qpos_adr
    if xp is np:
        qpos[a:a + 3] = PARK_OBJECT_XYZ_M
        return qpos
    return qpos.at[a:a + 3].set(jnp.asarray(PARK_OBJECT_XYZ_M))


def _errors(site_xpos, site_xmat, goal, core, xp):
    yaw = xp.arctan2(site_xmat[..., 1, 0], site_xmat[..., 0, 0]) - core.task_cfg.neutral_yaw_rad
    e_mm = 1000.0 * xp.linalg.norm(site_xpos[..., :2] - goal[..., :2], axis=-1)
    dyaw = xp.arctan2(xp.sin(yaw - goal[..., 2]), xp.cos(yaw - goal[..., 2]))
    return e_mm, xp.degrees(xp.abs(dyaw))


def run_mujoco(core, trials: Trials, model: mujoco.MjModel | None = None) -> TrialLog:
    """All trials on C MuJoCo, one after another."""
    m = model if model is not None else core.scene.model
    d = mujoco.MjData(m)
    ids, site = core.ids, core.ids.pusher_site
    ik = jax.jit(core.joint_targets)
    flim = m.actuator_forcerange[ids.arm_ctrl]
    vmax = np.asarray(servo.FRANKA_MAX_JOINT_VEL)
    T, n = trials.commands.shape[:2]
    err_mm, err_deg, err_z = np.zeros((T, n)), np.zeros((T, n)), np.zeros((T, n))
    h = core.task_cfg.pusher_height_m
    sat, flips, vratio = np.zeros(n, int), np.zeros(n, int), np.zeros(n)
    for i in range(n):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = _park_object(core, m.qpos0.copy(), np)
        d.qpos[ids.arm_qpos_adr] = trials.q_start[i]
        d.ctrl[ids.arm_ctrl] = trials.q_start[i]
        mujoco.mj_forward(m, d)
        ref = servo.at_rest(trials.q_start[i], np)
        prev = np.zeros(7)
        for k in range(T):
            q_cmd = np.asarray(ik(d.qpos[ids.arm_qpos_adr].astype(np.float32),
                                  trials.commands[k, i].astype(np.float32)), np.float64)
            for _ in range(core.substeps):
                ref, d.ctrl[ids.arm_ctrl] = core.servo_substep(ref, q_cmd, np)
                mujoco.mj_step(m, d)
                f = d.actuator_force[ids.arm_ctrl]
                at_hi, at_lo = f >= flim[:, 1] - 1e-6, f <= flim[:, 0] + 1e-6
                sat[i] += bool(np.any(at_hi | at_lo))
                flips[i] += int(np.sum((at_hi & (prev <= flim[:, 0] + 1e-6)) | (at_lo & (prev >= flim[:, 1] - 1e-6))))
                prev = f.copy()
                vratio[i] = max(vratio[i], float(np.max(np.abs(d.qvel[ids.arm_dof_adr]) / vmax)))
                err_z[k, i] = max(err_z[k, i], 1000.0 * abs(d.site_xpos[site][2] - h))
            e = _errors(d.site_xpos[site], d.site_xmat[site].reshape(3, 3), trials.goals[i], core, np)
            err_mm[k, i], err_deg[k, i] = e
    return TrialLog(err_mm, err_deg, sat, flips, vratio, err_z)


def run_mjx(env, trials: Trials) -> TrialLog:
    """All trials at once on MJX (one world per trial), with ``env`` a ``PushEnv``
    (its backend and its model; the object is parked out of reach)."""
    from mujoco import mjx

    core, ids, site = env.core, env.core.ids, env.core.ids.pusher_site
    m = env._model(jnp.asarray(ids.nominal_mass), jnp.asarray(core.nominal_friction))
    flim = jnp.asarray(env._mj_model.actuator_forcerange[ids.arm_ctrl])
    vmax = jnp.asarray(servo.FRANKA_MAX_JOINT_VEL)
    goals = jnp.asarray(trials.goals, jnp.float32)

    def init(q0):
        d = env._make_data()
        qpos = _park_object(core, jnp.asarray(env._mj_model.qpos0), jnp).at[ids.arm_qpos_adr].set(q0)
        d = d.replace(qpos=qpos, ctrl=d.ctrl.at[ids.arm_ctrl].set(q0))
        return mjx.forward(m, d)

    h = core.task_cfg.pusher_height_m

    def tick(carry, cmd_goal):
        d, ref, prev, sat, flips, vr = carry
        cmd, goal = cmd_goal
        q_cmd = core.joint_targets(d.qpos[ids.arm_qpos_adr], cmd)

        def sub(_, c):
            (d, ref, prev, sat, flips, vr), ez = c
            ref, ctrl = core.servo_substep(ref, q_cmd, jnp)
            d = mjx.step(m, d.replace(ctrl=d.ctrl.at[ids.arm_ctrl].set(ctrl)))
            f = d.actuator_force[ids.arm_ctrl]
            hi, lo = f >= flim[:, 1] - 1e-4, f <= flim[:, 0] + 1e-4
            sat = sat + jnp.any(hi | lo)
            flips = flips + jnp.sum((hi & (prev <= flim[:, 0] + 1e-4)) | (lo & (prev >= flim[:, 1] - 1e-4)))
            vr = jnp.maximum(vr, jnp.max(jnp.abs(d.qvel[ids.arm_dof_adr]) / vmax))
            ez = jnp.maximum(ez, 1000.0 * jnp.abs(d.site_xpos[site][2] - h))
            return (d, ref, f, sat, flips, vr), ez
        (d, ref, prev, sat, flips, vr), ez = jax.lax.fori_loop(
            0, core.substeps, sub, ((d, ref, prev, sat, flips, vr), jnp.zeros(())))
        e = _errors(d.site_xpos[site], d.site_xmat[site], goal, core, jnp)
        return (d, ref, prev, sat, flips, vr), (*e, ez)

    def trial(q0, cmds, goal):
        d = init(q0)
        carry = (d, servo.at_rest(q0, jnp), jnp.zeros(7), jnp.zeros((), jnp.int32), jnp.zeros((), jnp.int32),
                 jnp.zeros(()))
        carry, (e_mm, e_deg, e_z) = jax.lax.scan(tick, carry, (cmds, jnp.broadcast_to(goal, (cmds.shape[0], 3))))
        return e_mm, e_deg, carry[3], carry[4], carry[5], e_z

    cmds = jnp.asarray(np.swapaxes(trials.commands, 0, 1), jnp.float32)   # (n, T, 3)
    out = jax.jit(jax.vmap(trial))(jnp.asarray(trials.q_start, jnp.float32), cmds, goals)
    e_mm, e_deg, sat, flips, vr, e_z = (np.asarray(x) for x in out)
    return TrialLog(e_mm.T, e_deg.T, sat, flips, vr, e_z.T)


def summarize(trials: Trials, log: TrialLog, dt: float) -> dict:
    """Settled errors (end of the hold), settling times, height errors on the way and
    force-limit counts."""
    n = trials.goals.shape[0]
    idx = np.minimum(trials.arrive_tick + trials.hold_ticks, log.err_mm.shape[0] - 1)
    final_mm = log.err_mm[idx, np.arange(n)]
    final_deg = log.err_deg[idx, np.arange(n)]
    settle = np.full(n, np.inf)
    for i in range(n):
        a, b = trials.arrive_tick[i], idx[i]
        ok = (log.err_mm[a:b + 1, i] <= TOL_MM) & (log.err_deg[a:b + 1, i] <= TOL_DEG)
        bad = np.nonzero(~ok)[0]
        if ok[-1]:
            settle[i] = 0.0 if bad.size == 0 else (bad[-1] + 1) * dt
    def stats(x):  # "higher": an observed value, also where some are inf (never settled)
        return {"median": float(np.percentile(x, 50, method="higher")),
                "p95": float(np.percentile(x, 95, method="higher")), "max": float(np.max(x))}
    return {
        "trials": int(n),
        "off_target": int(np.sum((final_mm > TOL_MM) | (final_deg > TOL_DEG))),
        "settled_xy_mm": stats(final_mm),
        "settled_yaw_deg": stats(final_deg),
        "settle_time_s": stats(settle),
        "height_error_mm": stats(log.err_z_mm.max(axis=0)),   # per trial: its worst tick
        "settled_within_0.5s": int(np.sum(settle <= 0.5)),
        "substeps_at_force_limit": int(log.sat_substeps.sum()),
        "force_limit_flips": int(log.limit_flips.sum()),
        "max_joint_vel_over_limit": float(log.max_vel_ratio.max()),
    }


def delivery(env_factory, action, steps: int = 30, seeds=(0, 1, 2)) -> float:
    """Mean fraction of the commanded motion that a constant action delivers on a
    ``MujocoPushEnv`` (the env's own step: IK, motion generator, physics), along the one
    axis the action moves: ``action`` = ``[dx, 0, 0]``, ``[0, dy, 0]`` or ``[0, 0, dtheta]``."""
    env = env_factory()
    action = np.asarray(action, float)
    axis = int(np.argmax(np.abs(action)))
    scale = env.cfg.task.max_dyaw_rad if axis == 2 else env.cfg.task.max_dxy_m
    obs_index = (5, 6, 2)[axis]  # ex, ey, theta
    out = []
    for s in seeds:
        obs = env.reset(jax.random.PRNGKey(s))
        x0 = float(obs[obs_index])
        for _ in range(steps):
            obs, _, _ = env.step(action)
        out.append((float(obs[obs_index]) - x0) / (steps * action[axis] * scale))
    return float(np.mean(out))


def yaw_delivery(env_factory, action: float = 0.2, steps: int = 30, seeds=(0, 1, 2)) -> float:
    """``delivery`` of yaw-only actions."""
    return delivery(env_factory, [0.0, 0.0, action], steps, seeds)
