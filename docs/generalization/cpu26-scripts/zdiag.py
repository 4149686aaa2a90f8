"""Diagnostic: TCP height error per step, split by contact / free motion and by action size."""
import dataclasses, sys
import numpy as np
from pushjax.config import EnvConfig
from pushjax.mujoco_env import MujocoPushEnv
from pushjax.policy import load_policy
from pushjax.evaluation.runner import mujoco_keys

pol = load_policy("checkpoints/contact_family_anywhere_ft2")
h = float(sys.argv[2]); n = int(sys.argv[3])
task = dataclasses.replace(pol.task, pusher_height_m=h).for_evaluation().validate()
env = MujocoPushEnv(EnvConfig(object_name=None, object_xml=sys.argv[1], task=task))
site = env.core.ids.pusher_site
rows = []
for ep, k in enumerate(mujoco_keys(0, n)):
    obs = env.reset(k); target = np.asarray(env.params.target_xy)
    while True:
        a = np.asarray(pol.act(obs, target), np.float64)
        obs, done, info = env.step(a)
        z = env.data.site_xpos[site][2]
        tilt = env.data.site_xmat[site].reshape(3, 3)[2, 2]  # z of the site's z axis (-1: pointing down)
        rows.append((ep, env.steps, z - h, info.contact, np.linalg.norm(a[:2]), abs(a[2]), info.toppled, tilt))
        if done: break
r = np.array(rows, float)
dz = r[:, 2] * 1000
for name, m in [("all", np.ones(len(r), bool)), ("contact", r[:, 3] > 0), ("free", r[:, 3] == 0),
                ("free, |dxy|>0.8", (r[:, 3] == 0) & (r[:, 4] > 0.8)), ("free, |dyaw|>0.8", (r[:, 3] == 0) & (r[:, 5] > 0.8)),
                ("toppled", r[:, 6] > 0)]:
    if m.sum():
        print(f"{name:18s} n {m.sum():5d}  dz mm: min {dz[m].min():6.2f} p1 {np.percentile(dz[m],1):6.2f} med {np.median(dz[m]):6.2f} p99 {np.percentile(dz[m],99):6.2f} max {dz[m].max():6.2f}")
worst = np.argsort(np.abs(dz))[-8:]
for i in worst:
    print("worst", r[i, :2].astype(int), f"dz {dz[i]:.2f} mm contact {int(r[i,3])} |a_xy| {r[i,4]:.2f} |a_yaw| {r[i,5]:.2f} toppled {int(r[i,6])} zz {r[i,7]:.3f}")
