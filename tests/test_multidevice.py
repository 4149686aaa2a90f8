"""Data-parallel training on two fake CPU devices keeps parameters identical on both."""
import json
import os
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent("""
    import json, sys
    from pushjax.config import EnvConfig, SACConfig, TaskConfig, TrainConfig
    from pushjax.training import sac
    import jax
    assert jax.local_device_count() == 2, jax.devices()
    cfg = TrainConfig(env=EnvConfig(task=TaskConfig(max_steps=10)), num_envs=4, total_steps=120, epochs=1,
                      eval_episodes=2, devices=2,
                      sac=SACConfig(batch_size=16, min_replay_size=16, hidden_sizes=(16, 16), replay_buffer_size=2000))
    res = sac.train(cfg, sys.argv[1], quiet=True)
    print(json.dumps(res.records[-1]))
""")


def test_two_device_training_keeps_replicas_identical(tmp_path):
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2", JAX_PLATFORMS="cpu")
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path)], env=env, capture_output=True,
                         text=True, timeout=900, cwd=os.path.dirname(os.path.dirname(__file__)))
    assert out.returncode == 0, out.stderr[-3000:]
    rec = json.loads(out.stdout.strip().splitlines()[-1])
    assert rec["devices"] == 2 and rec["devices_in_sync"] is True
    cfg = json.loads((tmp_path / "config.json").read_text())
    assert cfg["devices"] == 2
