"""Diagnostic: what a failing episode of a policy on one shape does (C MuJoCo, its own arm)."""
import sys, numpy as np, jax
from pushjax.config import EnvConfig, StallExplorationConfig, RandomizationConfig
import os
from pushjax.mujoco_env import MujocoPushEnv
from pushjax.policy import load_policy
from pushjax.stall_exploration import StallExploringPolicy
from pushjax.evaluation.runner import mujoco_keys
ckpt, xml, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
pol = load_policy(ckpt)
task = pol.task.for_evaluation().validate()
pol = StallExploringPolicy(pol, StallExplorationConfig(), task)
env = MujocoPushEnv(EnvConfig(object_name=os.path.basename(xml)[:-4], object_xml=xml, task=task, randomization=RandomizationConfig(randomize_physics=True)))
out = []
for ep, k in enumerate(mujoco_keys(0, n)):
    obs = env.reset(k); target = np.asarray(env.params.target_xy); pol.reset(k)
    rows = []
    while True:
        s0 = pol.sampled_steps
        a = np.asarray(pol.act(obs, target), np.float64)
        obs, done, info = env.step(a)
        rows.append((env.steps, info.d2, int(info.contact), *a, pol.sampled_steps - s0, *obs))
        if done: break
    r = np.array(rows, float)
    succ = bool(getattr(info, 'success', False))
    out.append((ep, succ, r))
    print(ep, "success" if succ else "FAIL", "steps", len(r), "contact frac %.2f" % r[:, 2].mean(), "sampled", int(r[:, 6].sum()), "d2 end %.3f" % r[-1,1], flush=True)
np.save(sys.argv[4], np.array(out, dtype=object), allow_pickle=True)
