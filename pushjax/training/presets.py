"""Training presets as ``TrainConfig`` values (``train.py --preset NAME``; options given on the
command line replace single fields).

* ``paper``: the paper (section 3.4, the SpinningUp SAC defaults: batch 100, lr 1e-3, buffer 1e6,
  discount 0.99, polyak 0.995, alpha 0.2 fixed), Eq. 6 unshaped, 3M steps, and SpinningUp's one
  gradient update per environment step (UTD 1): with 64 envs, 64 updates per vectorized step.
  ``UTD_ONE`` presets keep that ratio when ``--num-envs`` changes.
* ``fast`` (the default): the measured best recipe (BENCHMARKS.md): 256 envs x 32 updates of batch
  256 (UTD 1/8), 128x128 networks, critic LayerNorm, 3-step returns, success bonus 50 and
  progress shaping 30/m. 3-step returns: at 64 envs on the CPU two of two seeds reached >= 95 %
  by 82k env steps with them, one of two without (BENCHMARKS.md); the H100 figures below were
  measured with one-step returns (``--n-step 1``).
  Eq. 6 pays ~0 for leaning on the object, as much as for pushing it, so without shaping nothing
  but the rare success tells the learner to move it (README). On the arm that tracks, seed 0
  without LayerNorm stayed at 0 % for 641k steps and reached 100 % at 322k with it (CPU). On one
  H100 with MJX-Warp: >= 95 % after 204,800 env steps, 57 s from process start.
* ``smoke``: finishes in a few minutes on a 2-core CPU (MJX-Warp); proves the pipeline, not the result.
"""
from __future__ import annotations

from pushjax.config import EnvConfig, SACConfig, TaskConfig, TrainConfig

DEFAULT_PRESET = "fast"

PRESETS: dict[str, TrainConfig] = {
    "paper": TrainConfig(num_envs=64, sac=SACConfig(grad_updates_per_step=64)),
    "fast": TrainConfig(
        num_envs=256, total_steps=600_000, epochs=15,
        sac=SACConfig(batch_size=256, grad_updates_per_step=32, learning_rate=1e-3, min_replay_size=4096,
                      hidden_sizes=(128, 128), critic_layer_norm=True, n_step=3),
        env=EnvConfig(task=TaskConfig(success_bonus=50.0, progress_shaping_per_m=30.0))),
    "smoke": TrainConfig(
        num_envs=16, total_steps=4_000, epochs=2, eval_episodes=8,
        sac=SACConfig(batch_size=64, grad_updates_per_step=1, min_replay_size=256, hidden_sizes=(64, 64))),
}
UTD_ONE = frozenset({"paper"})  # gradient updates per vectorized step follow --num-envs
