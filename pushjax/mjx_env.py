"""PushEnv: the pushing task on MJX, as a Brax ``Env`` (jit- and vmap-able).

Physics backend ``impl``: ``"warp"`` (MJX's Warp backend; fast on CPU, needs warp-lang) or
``"jax"`` (MJX's JAX backend; GPU). ``"auto"`` picks warp where it imports, else jax.

One control step (20 Hz): observation -> action ``[dx, dy, dtheta]`` in [-1, 1]^3 ->
end-effector target (current pusher pose + scaled increment, clipped to the workspace) ->
JAX damped-least-squares IK (``pushjax.ik``) -> joint position targets -> ``substeps``
physics steps, each with the servo reference advanced toward the targets within Franka's
joint velocity and acceleration limits (``pushjax.servo``) -> contact sensors -> reward,
termination (``pushjax.task``).

Per-episode randomization lives in ``state.info`` (mass, friction, target; the servo
reference position and velocity live there too: ``EPISODE_INFO_KEYS``) and is applied
to the model inside ``step``; use ``pushjax.wrappers.wrap_for_training`` (a fresh draw at
every reset, unlike Brax's AutoResetWrapper, which replays the first reset state).

A state whose physics turns non-finite ends its episode with zero reward and a zero
observation, is counted in ``metrics['nonfinite']`` and is reset by the wrapper.
"""
from __future__ import annotations

import functools
import importlib.util

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from brax.envs.base import Env, State
from mujoco import mjx

from pushjax import contact, franka, randomization, servo, task
from pushjax.config import ConfigError, EnvConfig
from pushjax.ik import PandaKinematics
from pushjax.scene import Scene, build_scene, object_nominal_friction, object_rest_height

READY_Q = np.array(franka.READY_Q)
WARP_NACONMAX = 24   # contact slots per world (box-plane 4 + pusher-object up to 8, margin)
WARP_NJMAX = 128     # constraint rows per world
# Warp's contact buffer is one pool shared by every world of a vmapped batch, so it is sized
# for the largest batch the env will run in (``max_worlds``).
# ``state.info`` entries that belong to one episode (a fresh reset replaces them).
EPISODE_INFO_KEYS = ("rng", "target", "mass", "friction", "servo_pos", "servo_vel")


def warp_available() -> bool:
    return importlib.util.find_spec("warp") is not None


def _warp_sees_the_gpu() -> bool:
    """On a JAX GPU backend, whether Warp finds a CUDA device too (else it would run on the CPU)."""
    import warp as wp  # noqa: PLC0415

    wp.config.quiet = True
    return wp.get_cuda_device_count() > 0


def resolve_impl(impl: str) -> str:
    """The MJX backend for ``impl``. ``auto``: Warp where warp-lang is installed (on the GPU it
    measured 1.6-2.1x MJX-JAX's control steps/s, BENCHMARKS.md 2026-12-16; on the CPU ~700x),
    unless JAX runs on a GPU that Warp cannot see; else JAX. Raises ConfigError (one line)
    for ``warp`` without warp-lang, or on a GPU that Warp finds no CUDA device for."""
    if impl not in ("auto", "jax", "warp"):
        raise ConfigError(f"unknown physics backend {impl!r}; use auto, jax or warp")
    if impl == "jax":
        return impl
    if not warp_available():
        if impl == "warp":
            raise ConfigError("--impl warp needs warp-lang: pip install 'pushjax[warp]' (or warp-lang); "
                              "or use --impl jax")
        return "jax"
    if jax.default_backend() == "gpu" and not _warp_sees_the_gpu():
        if impl == "warp":
            raise ConfigError("--impl warp: JAX runs on a GPU but Warp finds no CUDA device (check the "
                              "NVIDIA driver / CUDA for warp-lang); or use --impl jax")
        return "jax"
    return "warp"


def _quiet_solver_warnings(mx):
    """MJX-Warp prints "solver / linesearch iterations limit reached" whenever a world's Newton
    solve uses all its iterations (MJX-JAX and C MuJoCo run the same fixed counts silently; with
    the arm's faster pushes a smoke run printed thousands of these lines). Those two bits are
    cleared; the buffer-overflow warnings (contacts, constraint rows) stay on."""
    import mujoco.mjx.third_party.mujoco_warp as mjw

    opt = mx.opt._impl
    bits = int(mjw.OverflowType.ITERATIONS) | int(mjw.OverflowType.LS_ITERATIONS)
    return mx.replace(opt=mx.opt.replace(_impl=opt.replace(warn_overflow=int(opt.warn_overflow) & ~bits)))


def metric_names(cfg: EnvConfig) -> tuple[str, ...]:
    # The reward terms, as the shared task definition returns them for this configuration
    # (evaluated once on a dummy view, so the names cannot drift from pushjax.task).
    z2 = np.zeros(2)
    dummy = task.TaskView(z2, np.zeros(()), z2, z2, contact.no_contact(np))
    terms = tuple(task.evaluate_step(dummy, dummy, cfg.task, np).terms)
    return tuple(f"reward/{t}" for t in terms) + (
        "theta", "d3", "contact", "d1", "d2", "final_d2", "success", "failure", "nonfinite")


class TaskModel:
    """What both simulators share: scene, kinematics, home posture, nominal physics."""

    def __init__(self, cfg: EnvConfig, scene: Scene | None = None):
        self.cfg = cfg
        self.task_cfg = cfg.task.validate()
        self.scene = scene or build_scene(cfg.object_xml or cfg.object_name)
        m = self.scene.model
        self.ids = self.scene.ids
        self.kin = PandaKinematics.from_model(m)
        self.substeps = max(1, int(round(self.task_cfg.control_dt / m.opt.timestep)))
        self.substep_dt = float(m.opt.timestep)
        # Velocity feed-forward of the position servos, s: ctrl = q_ref + (kv / kp) v_ref makes
        # the actuator force kp (q_ref - q) + kv (v_ref - qdot), a PD tracking controller.
        arm = self.ids.arm_ctrl
        self.servo_lead_s = np.asarray(-m.actuator_biasprm[arm, 2] / m.actuator_gainprm[arm, 0])
        self.rest_height = object_rest_height(m, self.ids)
        self.nominal_friction = object_nominal_friction(m, self.ids)
        h = self.task_cfg.pusher_height_m
        start = jnp.array([*self.task_cfg.pusher_start_xy_m, h])
        self.q_home = np.asarray(self.kin.solve(jnp.asarray(READY_Q), start, self.task_cfg.neutral_yaw_rad,
                                                jnp.asarray(READY_Q), iterations=60))

    def episode(self, key) -> randomization.EpisodeParams:
        return randomization.draw_episode(key, self.cfg.randomization, self.task_cfg,
                                          self.ids.nominal_mass, self.nominal_friction)

    def start_q(self, pusher_xy):
        """Joint configuration with the pusher at ``pusher_xy`` (IK from the home posture)."""
        p = jnp.concatenate([pusher_xy, jnp.array([self.task_cfg.pusher_height_m])])
        return self.kin.solve(jnp.asarray(self.q_home), p, self.task_cfg.neutral_yaw_rad,
                              jnp.asarray(self.q_home), iterations=8)

    def joint_targets(self, q_now, ee_target):
        """IK joint targets (7,) for an end-effector target ``(x, y, theta)``."""
        t = self.task_cfg
        p = jnp.stack([ee_target[0], ee_target[1], jnp.asarray(t.pusher_height_m, ee_target.dtype)])
        return self.kin.solve(q_now, p, ee_target[2] + t.neutral_yaw_rad, jnp.asarray(self.q_home),
                              iterations=t.ik_iterations, damping=t.ik_damping, posture_gain=t.ik_posture_gain)

    def servo_substep(self, ref: servo.ServoReference, q_cmd, xp) -> tuple[servo.ServoReference, object]:
        """One physics substep of the arm's motion generator toward the IK targets ``q_cmd``
        (``task.servo_profile``; see ``pushjax.servo``): the new reference and the arm
        actuators' controls (7,) for this substep. With ``velocity_acceleration`` the controls
        carry velocity feed-forward (a smooth reference velocity); otherwise the position
        alone (a velocity that jumps to its limit would kick the arm)."""
        profile = self.task_cfg.servo_profile
        if profile == "step":
            return servo.ServoReference(q_cmd, xp.zeros_like(q_cmd)), q_cmd
        if profile == "velocity":
            ref = servo.advance(ref, q_cmd, self.substep_dt, servo.FRANKA_MAX_JOINT_VEL, None, xp)
            return ref, ref.position
        ref = servo.advance(ref, q_cmd, self.substep_dt, servo.FRANKA_MAX_JOINT_VEL, servo.FRANKA_MAX_JOINT_ACC, xp)
        return ref, ref.position + self.servo_lead_s * ref.velocity

    def initial_qpos(self, params: randomization.EpisodeParams, q_arm, xp):
        qpos = xp.asarray(self.scene.model.qpos0).copy() if xp is np else jnp.asarray(self.scene.model.qpos0)
        a = self.ids.object_qpos_adr
        obj = xp.concatenate([params.object_xy, xp.asarray([self.rest_height]),
                              randomization.yaw_quat(params.object_yaw, xp)])
        if xp is np:
            qpos[self.ids.arm_qpos_adr] = q_arm
            qpos[a:a + 7] = obj
            return qpos
        return qpos.at[self.ids.arm_qpos_adr].set(q_arm).at[a:a + 7].set(obj)


class PushEnv(Env):
    """Brax environment for the pushing task on MJX. See the module docstring."""

    def __init__(self, cfg: EnvConfig = EnvConfig(), scene: Scene | None = None, max_worlds: int = 1024):
        self.cfg = cfg
        self.max_worlds = max_worlds
        self.core = TaskModel(cfg, scene)
        self.impl = resolve_impl(cfg.impl)
        if self.impl == "warp":
            import warp as wp  # noqa: F401  (quiet the kernel-load log)
            wp.config.quiet = True
        m = self.core.scene.model
        self._mj_model = m
        self.mx = mjx.put_model(m, impl=self.impl)
        if self.impl == "warp":
            self.mx = _quiet_solver_warnings(self.mx)
        self._nominal = randomization.nominal_fields(self.mx)
        self._metric_names = metric_names(cfg)
        self._sensor_adr = tuple(int(a) for a in self.core.ids.contact_sensor_adr)

    # -- Brax Env interface ---------------------------------------------------------------
    @property
    def observation_size(self) -> int:
        return self.cfg.task.observation_size

    @property
    def action_size(self) -> int:
        return self.cfg.task.action_size

    @property
    def backend(self) -> str:
        return f"mjx-{self.impl}"

    def _model(self, mass, friction):
        f = randomization.object_physics(self._nominal, self.core.ids, mass, friction, jnp)
        return self.mx.replace(**f._asdict())

    def _make_data(self):
        if self.impl == "warp":
            return mjx.make_data(self._mj_model, impl="warp", naconmax=WARP_NACONMAX * self.max_worlds,
                                 njmax=WARP_NJMAX)
        return mjx.make_data(self.mx)

    def _view(self, d, target_xy, reading=None):
        if reading is None:
            reading = contact.decode(d.sensordata, self._sensor_adr, jnp)
        return task.view_from_data(d, self.core.ids, target_xy, self.cfg.task, reading, jnp)

    def _substeps(self, m, d, q_cmd, ref: servo.ServoReference):
        """Physics substeps of one control step toward the joint targets ``q_cmd``, with the
        contact reading over all of them. Returns (data, reading, servo reference)."""
        arm = self.core.ids.arm_ctrl

        def body(_, carry):
            x, ref, acc = carry
            ref, ctrl = self.core.servo_substep(ref, q_cmd, jnp)
            x = mjx.step(m, x.replace(ctrl=x.ctrl.at[arm].set(ctrl)))
            return x, ref, contact.add(acc, contact.decode(x.sensordata, self._sensor_adr, jnp))
        d, ref, acc = jax.lax.fori_loop(0, self.core.substeps, body, (d, ref, contact.empty_sum(jnp)))
        return d, contact.step_mean(acc, jnp), ref

    def reset(self, rng: jax.Array) -> State:
        rng, key = jax.random.split(rng)
        params = self.core.episode(key)
        q_arm = self.core.start_q(params.pusher_xy)
        d = self._make_data()
        ids = self.core.ids
        d = d.replace(qpos=self.core.initial_qpos(params, q_arm, jnp),
                      ctrl=d.ctrl.at[ids.arm_ctrl].set(q_arm),
                      mocap_pos=d.mocap_pos.at[ids.target_mocap].set(
                          jnp.concatenate([params.target_xy, jnp.zeros(1)])))
        # Kinematics only (positions, frames, sites): the observation needs nothing else, the start
        # is never in contact (sensordata stays zero = no contact), and the first mjx.step runs the
        # full forward pass anyway. mjx.forward here doubled the reset's compile time.
        d = mjx.kinematics(self._model(params.mass, params.friction), d)
        view = self._view(d, params.target_xy)
        obs = task.observe(view, self.cfg.task, jnp)
        zero = jnp.zeros(())
        metrics = {k: zero for k in self._metric_names}
        metrics["d1"] = obs[0]
        metrics["d2"] = obs[1]
        info = {"rng": rng, "target": params.target_xy, "mass": params.mass, "friction": params.friction,
                "servo_pos": q_arm, "servo_vel": jnp.zeros_like(q_arm)}
        return State(pipeline_state=d, obs=obs, reward=zero, done=zero, metrics=metrics, info=info)

    def step(self, state: State, action: jax.Array) -> State:
        d0 = state.pipeline_state
        info = state.info
        target_xy = info["target"]
        prev = self._view(d0, target_xy)
        ee = task.ee_target(prev, action, self.cfg.task, jnp)
        q_now = d0.qpos[self.core.ids.arm_qpos_adr]
        q_cmd = self.core.joint_targets(q_now, ee)
        m = self._model(info["mass"], info["friction"])
        ref = servo.ServoReference(info["servo_pos"], info["servo_vel"])
        d, reading, ref = self._substeps(m, d0, q_cmd, ref)
        view = self._view(d, target_xy, reading)
        res = task.evaluate_step(view, prev, self.cfg.task, jnp)
        obs = task.observe(view, self.cfg.task, jnp)

        finite = jnp.all(jnp.isfinite(d.qpos)) & jnp.all(jnp.isfinite(d.qvel)) & jnp.all(jnp.isfinite(obs))
        zero = jnp.zeros(())
        reward = jnp.where(finite, res.reward, zero)
        obs = jnp.where(finite, obs, jnp.zeros_like(obs))
        done = (res.outcome.success | res.outcome.failure | ~finite).astype(jnp.float32)
        g = res.geometry
        # The episode's last step (done, or truncation next): summed over an episode by
        # Brax's evaluator, final_d2 is the final object-target distance.
        last = (done > 0) | (info.get("steps", zero) + 1 >= self.cfg.task.max_steps)
        metrics = {f"reward/{k}": jnp.where(finite, v, zero) for k, v in res.terms.items()}
        metrics.update(theta=g.theta, d3=g.d3, contact=g.in_contact.astype(jnp.float32), d1=obs[0], d2=obs[1],
                       final_d2=jnp.where(last, obs[1], zero),
                       success=(res.outcome.success & finite).astype(jnp.float32),
                       failure=(res.outcome.failure & finite).astype(jnp.float32),
                       nonfinite=(~finite).astype(jnp.float32))
        metrics = {k: jnp.where(finite, v, zero) if k != "nonfinite" else v for k, v in metrics.items()}
        metrics = {**state.metrics, **metrics}  # keep keys wrappers added (e.g. Brax's eval 'reward')
        info = {**info, "servo_pos": ref.position, "servo_vel": ref.velocity}
        return state.replace(pipeline_state=d, obs=obs, reward=reward, done=done, metrics=metrics, info=info)


@functools.lru_cache(maxsize=None)
def make_env(cfg: EnvConfig = EnvConfig(), max_worlds: int = 1024) -> PushEnv:
    """A PushEnv for ``cfg`` (cached: building one compiles the scene and solves the home IK)."""
    return PushEnv(cfg, max_worlds=max_worlds)
