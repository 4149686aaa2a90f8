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
import numpy as np
from brax.envs.base import Env, State
from mujoco import mjx

from pushjax import contact, randomization, servo, task
from pushjax.config import ConfigError, EnvConfig
from pushjax.scene import Scene
from pushjax.task_model import TaskModel, end_of_step
WARP_NACONMAX = 24   # contact slots per world (box-plane 4 + pusher-object up to 8, margin)
WARP_NJMAX = 128     # constraint rows per world
# Warp's contact buffer is one pool shared by every world of a vmapped batch, so it is sized
# for the largest batch the env will run in (``max_worlds``).
# ``state.info`` entries that belong to one episode (a fresh reset replaces them).
EPISODE_INFO_KEYS = ("rng", "target", "mass", "friction", "servo_pos", "servo_vel", "slot")
# CUDA graph capture of MJX-Warp's kernels (a warp.JaxCallableGraphMode name: NONE, JAX, WARP, ...);
# None keeps MJX's default (WARP on a GPU, JAX on the CPU). bench/bench_env.py --warp-graph-mode.
WARP_GRAPH_MODE: str | None = None


def warp_available() -> bool:
    return importlib.util.find_spec("warp") is not None


def quiet_warp():
    """Import Warp with its per-module kernel-load log off (warnings stay); returns the module.
    Warp >= 1.10 reads ``config.log_level`` (older releases ``config.quiet``)."""
    import warp as wp  # noqa: PLC0415

    wp.config.quiet = True
    if hasattr(wp, "LOG_WARNING"):
        wp.config.log_level = wp.LOG_WARNING
    return wp


def _warp_sees_the_gpu() -> bool:
    """On a JAX GPU backend, whether Warp finds a CUDA device too (else it would run on the CPU)."""
    return quiet_warp().get_cuda_device_count() > 0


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
        "theta", "d3", "contact", "d1", "d2", "final_d2", "success", "failure", "nonfinite", "toppled")


class PushEnv(Env):
    """Brax environment for the pushing task on MJX. See the module docstring."""

    def __init__(self, cfg: EnvConfig = EnvConfig(), scene: Scene | None = None, max_worlds: int = 1024):
        self.cfg = cfg
        self.max_worlds = max_worlds
        self.core = TaskModel(cfg, scene)
        self.impl = resolve_impl(cfg.impl)
        if self.impl == "warp":
            quiet_warp()
        m = self.core.scene.model
        self._mj_model = m
        extra = {}
        if self.impl == "warp" and WARP_GRAPH_MODE is not None:
            import warp
            extra["graph_mode"] = getattr(warp.JaxCallableGraphMode, WARP_GRAPH_MODE)
        self.mx = mjx.put_model(m, impl=self.impl, **extra)
        if self.impl == "warp":
            self.mx = _quiet_solver_warnings(self.mx)
        self._nominal = randomization.nominal_fields(self.mx)
        self._gravcomp = jnp.asarray(m.body_gravcomp)  # a family's: 1 on every object (pushjax.scene)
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

    def program_digest(self) -> str:
        """SHA-256 of what ``step`` and ``reset`` close over besides the configuration: the
        compiled scene (the MjModel's MJB bytes), the task model's numbers, the backend and the
        Warp pool size (the program cache's key, ``pushjax.training.program_cache``)."""
        import hashlib  # noqa: PLC0415

        import mujoco  # noqa: PLC0415

        m = self._mj_model
        buf = np.zeros(mujoco.mj_sizeModel(m), np.uint8)
        mujoco.mj_saveModel(m, None, buf)
        h = hashlib.sha256(buf.tobytes())
        c = self.core
        for a in (c.q_home, c.servo_lead_s, c.rest_height, c.nominal_friction, c.substeps, c.substep_dt):
            h.update(np.asarray(a, np.float64).tobytes())
        h.update(f"{self.impl},{self.max_worlds},{WARP_GRAPH_MODE}".encode())
        return h.hexdigest()

    def _model(self, mass, friction, slot=0):
        ids = self.core.ids_for(slot)
        f = randomization.object_physics(self._nominal, ids, mass, friction, jnp)
        if self.core.slots == 1:
            return self.mx.replace(**f._asdict())
        # a family: every object floats (gravity compensated) except the active one
        return self.mx.replace(body_gravcomp=self._gravcomp.at[ids.object_body].set(0.0), **f._asdict())

    def _make_data(self):
        if self.impl == "warp":
            # A family's parked objects float out of reach (pushjax.task_model.PARK_LIFT_M): they
            # add no contacts or constraint rows, so the pools are the one-object scene's.
            return mjx.make_data(self._mj_model, impl="warp", naconmax=WARP_NACONMAX * self.max_worlds,
                                 njmax=WARP_NJMAX)
        return mjx.make_data(self.mx)

    def _view(self, d, target_xy, reading=None, slot=0):
        if reading is None:
            reading = contact.decode(d.sensordata, self._sensor_adr, jnp)
        return task.view_from_data(d, self.core.ids_for(slot), target_xy, self.cfg.task, reading, jnp)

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
        slot = jnp.asarray(params.slot, jnp.int32)
        d = mjx.kinematics(self._model(params.mass, params.friction, slot), d)
        view = self._view(d, params.target_xy, slot=slot)
        obs = task.observe(view, self.cfg.task, jnp)
        zero = jnp.zeros(())
        metrics = {k: zero for k in self._metric_names}
        metrics["d1"] = obs[0]
        metrics["d2"] = obs[1]
        info = {"rng": rng, "target": params.target_xy, "mass": params.mass, "friction": params.friction,
                "servo_pos": q_arm, "servo_vel": jnp.zeros_like(q_arm), "slot": slot}
        return State(pipeline_state=d, obs=obs, reward=zero, done=zero, metrics=metrics, info=info)

    def step(self, state: State, action: jax.Array) -> State:
        d0 = state.pipeline_state
        info = state.info
        target_xy = info["target"]
        slot = info["slot"]
        prev = self._view(d0, target_xy, slot=slot)
        ee = task.ee_target(prev, action, self.cfg.task, jnp)
        q_now = d0.qpos[self.core.ids.arm_qpos_adr]
        q_cmd = self.core.joint_targets(q_now, ee)
        m = self._model(info["mass"], info["friction"], slot)
        ref = servo.ServoReference(info["servo_pos"], info["servo_vel"])
        d, reading, ref = self._substeps(m, d0, q_cmd, ref)
        view = self._view(d, target_xy, reading, slot=slot)
        res = task.evaluate_step(view, prev, self.cfg.task, jnp)
        obs = task.observe(view, self.cfg.task, jnp)

        end = end_of_step(res, obs, d.qpos, d.qvel, jnp)
        finite = ~end.nonfinite
        zero = jnp.zeros(())
        obs, reward = end.obs, end.reward
        done = end.terminal.astype(jnp.float32)
        g = res.geometry
        # The episode's last step (done, or truncation next): summed over an episode by
        # Brax's evaluator, final_d2 is the final object-target distance.
        last = (done > 0) | (info.get("steps", zero) + 1 >= self.cfg.task.max_steps)
        metrics = {f"reward/{k}": jnp.where(finite, v, zero) for k, v in res.terms.items()}
        metrics.update(theta=g.theta, d3=g.d3, contact=g.in_contact.astype(jnp.float32), d1=obs[0], d2=obs[1],
                       final_d2=jnp.where(last, obs[1], zero), success=end.success.astype(jnp.float32),
                       failure=end.failure.astype(jnp.float32), nonfinite=end.nonfinite.astype(jnp.float32),
                       toppled=task.toppled(view).astype(jnp.float32))
        metrics = {k: jnp.where(finite, v, zero) if k != "nonfinite" else v for k, v in metrics.items()}
        metrics = {**state.metrics, **metrics}  # keep keys wrappers added (e.g. Brax's eval 'reward')
        info = {**info, "servo_pos": ref.position, "servo_vel": ref.velocity}
        return state.replace(pipeline_state=d, obs=obs, reward=reward, done=done, metrics=metrics, info=info)


@functools.lru_cache(maxsize=None)
def make_env(cfg: EnvConfig = EnvConfig(), max_worlds: int = 1024) -> PushEnv:
    """A PushEnv for ``cfg`` (cached: building one compiles the scene and solves the home IK)."""
    return PushEnv(cfg, max_worlds=max_worlds)
