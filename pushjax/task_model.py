"""What every backend of the task shares: ``TaskModel`` (scene, kinematics, home posture,
nominal physics, servo and IK steps) and ``end_of_step`` (the finite check, masking and
termination flags at the end of a control step).

The MJX training env (``pushjax.mjx_env``), the C MuJoCo env (``pushjax.mujoco_env``) and the
simulated robot (``pushjax.real.robot``) build on it. It imports JAX (the IK is JAX code) but
neither Brax nor MJX, so the robot path does not pull them in.
"""
from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pushjax import franka, randomization, servo, task
from pushjax.config import EnvConfig
from pushjax.ik import PandaKinematics
from pushjax.scene import Scene, build_family_scene, build_scene, object_nominal_friction, object_rest_height

READY_Q = np.array(franka.READY_Q)
# A family scene's inactive objects are parked here, beyond the arm's reach (m, base frame),
# floating PARK_LIFT_M above their resting height: their gravity is compensated
# (``body_gravcomp`` 1, the active object's 0 per episode: ``PushEnv._model``), so they touch
# nothing and add no contacts or constraint rows to the physics.
PARK_X_M, PARK_Y0_M, PARK_DY_M, PARK_LIFT_M = 1.5, -1.0, 0.25, 0.3
FAMILY_KEY = 7919  # fold_in constant of the per-episode object choice
PUSHER_START_KEY = 104729  # fold_in constant of the per-episode pusher start (randomization.pusher_start)


class StepEnd(NamedTuple):
    """A control step's end, the same on every backend (arrays of ``xp``)."""

    obs: Any          # the observation; zeros where the physics is not finite
    reward: Any       # the step's reward; 0 where the physics is not finite
    success: Any      # bool: reached the target (finite physics only)
    failure: Any      # bool: the object left the workspace (finite physics only)
    nonfinite: Any    # bool: NaN/inf in qpos, qvel or the observation
    terminal: Any     # bool: success, failure or non-finite (the time limit is not terminal)


def end_of_step(res: task.StepResult, obs, qpos, qvel, xp) -> StepEnd:
    """Finite check (positions, velocities, observation), masking and termination flags of a
    step whose task result is ``res`` and observation ``obs``."""
    finite = xp.all(xp.isfinite(qpos)) & xp.all(xp.isfinite(qvel)) & xp.all(xp.isfinite(obs))
    zero = xp.zeros((), dtype=xp.asarray(res.reward).dtype)
    success = res.outcome.success & finite
    failure = res.outcome.failure & finite
    return StepEnd(obs=xp.where(finite, obs, xp.zeros_like(obs)), reward=xp.where(finite, res.reward, zero),
                   success=success, failure=failure, nonfinite=~finite, terminal=success | failure | ~finite)


def home_posture(kin: PandaKinematics, start_xy_m, height_m: float, yaw_rad: float) -> np.ndarray:
    """Joint angles (rad, (7,)) that put the pusher at ``start_xy_m`` (m, base frame), ``height_m``
    above the table, at yaw ``yaw_rad``: 60 IK iterations from the ready posture (one compiled
    program for every arm and pose: ``PandaKinematics.solve``)."""
    start = jnp.array([*start_xy_m, height_m])
    return np.array(kin.solve(jnp.asarray(READY_Q), start, yaw_rad, jnp.asarray(READY_Q), iterations=60))


class TaskModel:
    """What both simulators share: scene, kinematics, home posture, nominal physics."""

    def __init__(self, cfg: EnvConfig, scene: Scene | None = None):
        self.cfg = cfg
        self.task_cfg = cfg.task.validate()
        self.scene = scene or self._build_scene(cfg)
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
        self.q_home = home_posture(self.kin, self.task_cfg.pusher_start_xy_m, self.task_cfg.pusher_height_m,
                                   self.task_cfg.neutral_yaw_rad)

    @staticmethod
    def _build_scene(cfg: EnvConfig) -> Scene:
        if cfg.object_family:
            from pushjax import shapes  # noqa: PLC0415

            paths = shapes.family_files(cfg.object_family, cfg.family_count, cfg.family_seed)
            return build_family_scene(paths, f"family:{cfg.object_family}")
        return build_scene(cfg.object_xml or cfg.object_name)

    @property
    def slots(self) -> int:
        """Objects in the scene: 1, or a family's size (one active per episode)."""
        return self.ids.slots

    def episode(self, key) -> randomization.EpisodeParams:
        params = randomization.draw_episode(key, self.cfg.randomization, self.task_cfg,
                                            self.ids.nominal_mass, self.nominal_friction)
        if self.slots > 1:  # a family: which object this episode pushes (uniform)
            params = params._replace(slot=jax.random.randint(jax.random.fold_in(key, FAMILY_KEY), (), 0, self.slots))
        if self.cfg.randomization.pusher_start_anywhere_fraction > 0:  # off: the episodes are bit for bit as before
            radius = jnp.asarray(self.start_radius_m, jnp.float32)[params.slot]
            params = params._replace(pusher_xy=randomization.pusher_start(
                jax.random.fold_in(key, PUSHER_START_KEY), self.cfg.randomization, self.task_cfg,
                params.object_xy, radius, params.pusher_xy))
        return params

    @property
    def start_radius_m(self) -> np.ndarray:
        """(slots,) m: each object's bounding circle about its body origin (where
        ``EpisodeParams.object_xy`` places it; the footprint is about the CoM, offset from the
        origin by ``body_ipos``), which ``randomization.pusher_start`` keeps clear of."""
        i, m = self.ids, self.scene.model
        bodies = [i.object_body] if i.slot_bodies is None else list(i.slot_bodies)
        prints = [i.footprint_xy] if i.slot_footprint_xy is None else list(i.slot_footprint_xy)
        return np.array([np.linalg.norm(fp + m.body_ipos[b, :2], axis=-1).max() for b, fp in zip(bodies, prints)])

    def ids_for(self, slot):
        """The scene ids with the object fields of ``slot`` (a traced int in a family scene)."""
        if self.slots == 1:
            return self.ids
        i = self.ids
        return dataclasses.replace(i, object_body=jnp.asarray(i.slot_bodies)[slot],
                                   object_qpos_adr=jnp.asarray(i.slot_qpos_adr)[slot],
                                   object_dof_adr=jnp.asarray(i.slot_dof_adr)[slot],
                                   nominal_mass=jnp.asarray(i.slot_nominal_mass, jnp.float32)[slot],
                                   footprint_xy=jnp.asarray(i.slot_footprint_xy, jnp.float32)[slot])

    def start_q(self, pusher_xy):
        """Joint configuration with the pusher at ``pusher_xy`` (IK from the home posture):
        8 iterations for the home start (+/- jitter; kept as they were), 20 where the pusher
        may start anywhere (8 miss the corner x 0.30, y -0.30 by up to 35 mm; 20 reach it to 0.1 mm)."""
        p = jnp.concatenate([pusher_xy, jnp.array([self.task_cfg.pusher_height_m])])
        iterations = 20 if self.cfg.randomization.pusher_start_anywhere_fraction > 0 else 8
        return self.kin.solve(jnp.asarray(self.q_home), p, self.task_cfg.neutral_yaw_rad,
                              jnp.asarray(self.q_home), iterations=iterations)

    def joint_targets(self, q_now, ee_target):
        """IK joint targets (7,) for an end-effector target ``(x, y, theta)``."""
        t = self.task_cfg
        p = jnp.stack([ee_target[0], ee_target[1], jnp.asarray(t.pusher_height_m, ee_target.dtype)])
        return self.kin.solve(q_now, p, ee_target[2] + t.neutral_yaw_rad, jnp.asarray(self.q_home),
                              iterations=t.ik_iterations, damping=t.ik_damping, posture_gain=t.ik_posture_gain)

    def servo_substep(self, ref: servo.ServoReference, q_cmd, xp) -> tuple[servo.ServoReference, object]:
        """One physics substep of the arm's motion generator toward the IK targets ``q_cmd``
        (``task.servo_profile``; see ``pushjax.servo``): the new reference and the arm
        actuators' controls (7,) for this substep. With ``synchronized`` and ``velocity_acceleration``
        the controls carry velocity feed-forward (a smooth reference velocity); otherwise the position
        alone (a velocity that jumps to its limit would kick the arm)."""
        profile = self.task_cfg.servo_profile
        if profile == "step":
            return servo.ServoReference(q_cmd, xp.zeros_like(q_cmd)), q_cmd
        if profile == "velocity":
            ref = servo.advance(ref, q_cmd, self.substep_dt, servo.FRANKA_MAX_JOINT_VEL, None, xp)
            return ref, ref.position
        v_max, a_max = servo.FRANKA_MAX_JOINT_VEL, servo.FRANKA_MAX_JOINT_ACC
        if profile == "synchronized" and xp is np and np.ndim(q_cmd) == 1 and np.ndim(ref.position) == 1:
            ref = servo.advance_synchronized_one(ref, q_cmd, self.substep_dt, v_max, a_max)  # C MuJoCo: faster
        else:
            step = servo.advance_synchronized if profile == "synchronized" else servo.advance
            ref = step(ref, q_cmd, self.substep_dt, v_max, a_max, xp)
        return ref, ref.position + self.servo_lead_s * ref.velocity

    def initial_qpos(self, params: randomization.EpisodeParams, q_arm, xp):
        qpos = xp.asarray(self.scene.model.qpos0).copy() if xp is np else jnp.asarray(self.scene.model.qpos0)
        a = self.ids.object_qpos_adr
        obj = xp.concatenate([params.object_xy, xp.asarray([self.rest_height]),
                              randomization.yaw_quat(params.object_yaw, xp)])
        if self.slots > 1:  # the active object at the start pose, the others parked (jax only)
            qpos = qpos.at[self.ids.arm_qpos_adr].set(q_arm)
            for k, adr in enumerate(self.ids.slot_qpos_adr):
                parked = jnp.array([PARK_X_M, PARK_Y0_M + PARK_DY_M * k, self.rest_height + PARK_LIFT_M,
                                    1.0, 0.0, 0.0, 0.0])
                qpos = qpos.at[int(adr):int(adr) + 7].set(jnp.where(params.slot == k, obj, parked))
            return qpos
        if xp is np:
            qpos[self.ids.arm_qpos_adr] = q_arm
            qpos[a:a + 7] = obj
            return qpos
        return qpos.at[self.ids.arm_qpos_adr].set(q_arm).at[a:a + 7].set(obj)
