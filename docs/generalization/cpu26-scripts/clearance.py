"""Diagnostic: how close the pusher comes to the table at a given TCP height (ft2 policy, C MuJoCo)."""
import dataclasses, sys
import numpy as np, mujoco
from pushjax.config import EnvConfig
from pushjax.mujoco_env import MujocoPushEnv
from pushjax.policy import load_policy
from pushjax.evaluation.runner import run_mujoco_episode, mujoco_keys

pol = load_policy("checkpoints/contact_family_anywhere_ft2")
for h in map(float, sys.argv[2:]):
    task = dataclasses.replace(pol.task, pusher_height_m=h).for_evaluation().validate()
    cfg = EnvConfig(object_name=None, object_xml=sys.argv[1], task=task)
    env = MujocoPushEnv(cfg)
    m = env.model
    gp = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "pusher_fingers")
    gt = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table")
    site = env.core.ids.pusher_site
    zs, touch = [], 0
    def on_step(e):
        global touch
        d = e.data
        zs.append(d.site_xpos[site][2])
        for c in d.contact[:d.ncon]:
            if {c.geom1, c.geom2} == {gp, gt}:
                touch += 1; break
    keys = mujoco_keys(0, 20)
    succ = 0
    for k in keys:
        r, _ = run_mujoco_episode(env, pol, k, on_step=on_step)
        succ += r.success
    zs = np.array(zs)
    print(f"h {h:.3f}: TCP z min {zs.min()*1000:.2f} mm, max {zs.max()*1000:.2f} mm, |z-h| p99 {np.percentile(abs(zs-h),99)*1000:.2f} mm, "
          f"pusher-table contact at {touch} of {len(zs)} steps, success {succ}/20", flush=True)
