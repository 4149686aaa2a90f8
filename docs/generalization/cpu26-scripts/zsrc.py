"""Diagnostic: where the TCP height error comes from: the IK target (fk(q_cmd)), the motion
generator's reference (fk(ref)) or the servo tracking (actual vs reference). Also xy."""
import dataclasses, sys
import numpy as np, jax, jax.numpy as jnp, mujoco
from pushjax import task, contact
from pushjax.config import EnvConfig
from pushjax.mujoco_env import MujocoPushEnv
from pushjax.policy import load_policy
from pushjax.evaluation.runner import mujoco_keys

pol = load_policy("checkpoints/contact_family_anywhere_ft2")
h = float(sys.argv[2]); n = int(sys.argv[3])
import os
tk = dataclasses.replace(pol.task, pusher_height_m=h, servo_profile=os.environ.get("PROFILE", pol.task.servo_profile)).for_evaluation().validate()
env = MujocoPushEnv(EnvConfig(object_name=None, object_xml=sys.argv[1], task=tk))
core = env.core; ids = core.ids; site = ids.pusher_site
fk = jax.jit(core.kin.fk)
rows = []
for ep, k in enumerate(mujoco_keys(0, n)):
    obs = env.reset(k); target = np.asarray(env.params.target_xy)
    while True:
        a = np.asarray(pol.act(obs, target), np.float64)
        ee = task.ee_target(env._last_view, a, tk, np)
        q_now = env.data.qpos[ids.arm_qpos_adr].astype(np.float32)
        q_cmd = np.asarray(env._ik(q_now, ee.astype(np.float32)))
        zik = float(fk(jnp.asarray(q_cmd))[0][2]) - h
        zsub_ref, zsub_act = [], []
        # replicate env.step's substeps while sampling every substep
        acc = contact.empty_sum(np)
        for _ in range(core.substeps):
            env._servo, env.data.ctrl[ids.arm_ctrl] = core.servo_substep(env._servo, q_cmd.astype(np.float64), np)
            mujoco.mj_step(env.model, env.data)
            acc = contact.add(acc, contact.decode(env.data.sensordata, env._sensor_adr, np))
            zsub_ref.append(float(fk(jnp.asarray(env._servo.position, jnp.float32))[0][2]) - h)
            zsub_act.append(env.data.site_xpos[site][2] - h)
        env.steps += 1
        prev = env._last_view
        view = env._last_view = env.view(contact.step_mean(acc, np))
        res = task.evaluate_step(view, prev, tk, np)
        obs = task.observe(view, tk, np)
        from pushjax.mujoco_env import end_of_step
        end = end_of_step(res, obs, env.data.qpos, env.data.qvel, np)
        obs = end.obs
        rows.append((zik, min(zsub_ref, key=abs) if False else max(zsub_ref, key=abs), max(zsub_act, key=abs),
                     max(np.subtract(zsub_act, zsub_ref), key=abs), bool(res.geometry.in_contact)))
        if bool(end.terminal) or env.steps >= tk.max_steps: break
r = np.array(rows, float) * [1000, 1000, 1000, 1000, 1]
for i, name in enumerate(["IK target fk(q_cmd)", "reference fk(ref) worst substep", "actual worst substep", "actual - reference"]):
    x = r[:, i]
    print(f"{name:34s} dz mm: p1 {np.percentile(x,1):7.2f} med {np.median(x):6.2f} p99 {np.percentile(x,99):6.2f} max|.| {np.abs(x).max():6.2f}")
