"""The program cache (``pushjax.training.program_cache``): a stored program is loaded without
tracing, computes what the traced one computes, and any change to what decides it is a miss."""
import json
import os
import pickle
import shutil
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pushjax.config import SACConfig, TrainConfig
from pushjax.training import learner as lrn
from pushjax.training import program_cache as pc
from pushjax.training import replay

UPDATES = 4


def _toy():
    cfg = TrainConfig(num_envs=4, sac=SACConfig(batch_size=32, hidden_sizes=(16, 16), alpha=0.1,
                                                replay_buffer_size=512, min_replay_size=32))
    learner = lrn.Learner(cfg, None, obs_size=2, action_size=3, plan=lrn.layout(cfg, 1))
    rng = np.random.default_rng(0)
    n = 256
    obs = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    act = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
    buf = replay.insert(replay.init(n, 2, 3), replay.Transition(
        obs, act, -np.sum(act ** 2, axis=1).astype(np.float32), np.zeros(n, np.float32), obs, np.ones(n, np.float32)))
    state = lrn.replicate(learner.init(jax.random.PRNGKey(0)), 1)  # optax / flax / brax pytrees
    keys = jax.random.split(jax.random.PRNGKey(1), 1)
    return learner, (state, lrn.replicate(buf, 1), keys)


def _program(learner, traces, devices=1):
    """SAC updates through the device map (collectives on the devices axis), counting traces."""
    def many(s, buf, key):
        traces.append(1)

        def body(s, k):
            k1, k2 = jax.random.split(k)
            return learner.update(s, replay.sample(buf, k1, 32), k2)
        return jax.lax.scan(body, s, jax.random.split(key, UPDATES))
    return lrn.device_mapped(many, devices)


def _compile(tmp_path, parts=("a",), traces=None):
    learner, args = _toy()
    traces = [] if traces is None else traces
    out_like = (args[0], jnp.zeros((1, UPDATES, 3)))
    got = pc.compile_program(_program(learner, traces), args, out_like=out_like, name="toy", parts=parts,
                             cache_dir=str(tmp_path))
    return got, args, traces


def _leaves(tree):
    return [np.asarray(x) for x in jax.tree.leaves(tree)]


def test_a_stored_program_is_loaded_without_tracing_and_computes_the_same(tmp_path):
    first, args, traces = _compile(tmp_path)
    assert first.source == "traced" and len(traces) == 1
    assert len(list((tmp_path / "programs").glob("toy-*.exported"))) == 1
    second, _, traces2 = _compile(tmp_path)
    assert second.source == "cache" and traces2 == []  # the Python function never ran
    a, b = first.call(*args), second.call(*args)
    assert jax.tree.structure(a) == jax.tree.structure(b)
    for x, y in zip(_leaves(a), _leaves(b)):
        np.testing.assert_array_equal(x, y)
    learner, _ = _toy()
    plain = jax.jit(_program(learner, []))(*args)  # and what jax.jit computes, bit for bit
    for x, y in zip(_leaves(plain), _leaves(b)):
        np.testing.assert_array_equal(x, y)
    assert int(b[0].grad_steps[0]) == UPDATES


def test_a_program_of_unknown_result_structure_stores_and_restores_it(tmp_path):
    learner, args = _toy()

    def compile_(traces):
        return pc.compile_program(_program(learner, traces), args, name="toy", parts=("t",), cache_dir=str(tmp_path))
    first = compile_(traces := [])
    assert first.source == "traced" and len(traces) == 1
    second = compile_(traces2 := [])
    assert second.source == "cache" and traces2 == []
    a, b = first.call(*args), second.call(*args)
    assert jax.tree.structure(a) == jax.tree.structure(b) == jax.tree.structure((args[0], jnp.zeros(())))
    for x, y in zip(_leaves(a), _leaves(b)):
        np.testing.assert_array_equal(x, y)
    # an entry without its structure is not loaded: removed and traced again
    (tree,) = (tmp_path / "programs").glob("toy-*.tree")
    tree.unlink()
    third = compile_(traces3 := [])
    assert third.source.startswith("traced (unreadable cache entry removed") and len(traces3) == 1
    assert len(list((tmp_path / "programs").glob("toy-*.tree"))) == 1  # stored again


def test_different_settings_are_a_miss(tmp_path):
    _compile(tmp_path, parts=("a",))
    other, _, traces = _compile(tmp_path, parts=("b",))
    assert other.source == "traced" and len(traces) == 1
    assert len(list((tmp_path / "programs").glob("toy-*.exported"))) == 2


def test_an_unreadable_entry_is_traced_again(tmp_path):
    _compile(tmp_path)
    (entry,) = (tmp_path / "programs").glob("toy-*.exported")
    entry.write_bytes(b"not a program")
    again, args, traces = _compile(tmp_path)
    assert again.source.startswith("traced (unreadable cache entry removed") and len(traces) == 1
    assert int(again.call(*args)[0].grad_steps[0]) == UPDATES
    assert _compile(tmp_path)[0].source == "cache"  # the entry was replaced by a good one


def test_an_entry_with_other_results_is_removed_and_traced_again(tmp_path):
    _compile(tmp_path)
    (entry,) = (tmp_path / "programs").glob("toy-*.exported")
    other = jax.export.export(jax.jit(lambda x: [x * 2]))(jnp.zeros(3))  # loads fine, wrong results
    entry.write_bytes(bytes(other.serialize()))
    again, args, traces = _compile(tmp_path)
    assert again.source.startswith("traced (unreadable cache entry removed: ValueError") and len(traces) == 1
    assert int(again.call(*args)[0].grad_steps[0]) == UPDATES


def test_a_failed_export_falls_back_to_tracing(tmp_path, monkeypatch):
    def refuse(*a, **k):
        raise RuntimeError("no export here")
    monkeypatch.setattr(jax.export, "export", refuse)
    got, args, _ = _compile(tmp_path)
    assert got.source == "traced (not cached: no export here)"
    assert not list(tmp_path.rglob("*.exported"))
    assert int(got.call(*args)[0].grad_steps[0]) == UPDATES


def test_an_unwritable_cache_still_compiles_from_the_export(tmp_path):
    blocked = tmp_path / "file"
    blocked.write_text("a file where the cache directory should be")
    got, args, traces = _compile(blocked)
    assert got.source.startswith("traced (not stored") and len(traces) == 1
    assert int(got.call(*args)[0].grad_steps[0]) == UPDATES


def test_without_a_cache_directory_nothing_is_stored(tmp_path):
    learner, args = _toy()
    got = pc.compile_program(_program(learner, []), args, out_like=(args[0], jnp.zeros((1, UPDATES, 3))),
                             name="toy", cache_dir=None)
    assert got.source == "traced" and not (tmp_path / "programs").exists()


def test_the_source_digest_follows_package_and_scene_files(tmp_path, monkeypatch):
    (tmp_path / "pushjax").mkdir()
    (tmp_path / "mjcf").mkdir()
    (tmp_path / "pushjax" / "a.py").write_text("x = 1\n")
    (tmp_path / "mjcf" / "scene.xml").write_text("<mujoco/>\n")
    monkeypatch.setattr(pc, "ROOT", tmp_path)
    digests = []
    for change in (None, ("pushjax/a.py", "x = 2\n"), ("mjcf/scene.xml", "<mujoco model='b'/>\n")):
        if change:
            (tmp_path / change[0]).write_text(change[1])
        pc.source_digest.cache_clear()
        digests.append(pc.source_digest())
    pc.source_digest.cache_clear()
    assert len(set(digests)) == 3


@pytest.mark.parametrize("setting,expected", [("", True), ("0", False), ("off", False), ("1", True)])
def test_the_cache_follows_the_compile_cache_and_its_switch(monkeypatch, setting, expected):
    monkeypatch.setenv("PUSHJAX_PROGRAM_CACHE", setting)
    assert pc.enabled("/some/dir") is expected
    assert pc.enabled(None) is False


E2E = """
import json, os, sys
import jax
from pushjax.compile_cache import enable_compile_cache
assert enable_compile_cache() == sys.argv[2]
from pushjax.config import EnvConfig, SACConfig, TaskConfig, TrainConfig
from pushjax.training import sac
cfg = TrainConfig(env=EnvConfig(impl="jax", task=TaskConfig(max_steps=3)), num_envs=2, total_steps=8, epochs=1,
                  eval_episodes=2, steps_per_call=2,
                  sac=SACConfig(batch_size=4, min_replay_size=4, hidden_sizes=(8, 8), replay_buffer_size=64))
out = []
for run in ("a", "b", "c"):
    os.environ["PUSHJAX_PROGRAM_CACHE"] = "0" if run == "c" else "1"  # c: plain jax.jit
    res = sac.train(cfg, sys.argv[1] + run, quiet=True)
    out.append({"source": res.records[0]["program_source"], "reset": res.records[0]["reset_source"],
                "returns": [r["mean_return"] for r in res.records], "d2": [r["final_distance_m"] for r in res.records]})
print(json.dumps(out))
"""


def test_the_mjx_training_program_round_trips_through_the_cache(tmp_path):
    """MJX-JAX's whole training program (physics, IK, reward, SAC) exports, and the loaded one
    trains and evaluates exactly like the traced one and like plain jax.jit (three runs of the
    same configuration)."""
    env = dict(os.environ, JAX_PLATFORMS="cpu", PUSHJAX_JAX_CACHE=str(tmp_path / "xla"))
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    res = subprocess.run([sys.executable, "-c", E2E, str(tmp_path / "run"), str(tmp_path / "xla")], env=env,
                         capture_output=True, text=True, timeout=900,
                         cwd=os.path.dirname(os.path.dirname(__file__)))
    assert res.returncode == 0, res.stderr[-3000:]
    first, second, plain = json.loads(res.stdout.strip().splitlines()[-1])
    assert (first["source"], second["source"], plain["source"]) == ("traced", "cache", "traced")
    assert (first["reset"], second["reset"], plain["reset"]) == ("traced", "cache", "traced")
    assert first["returns"] == second["returns"] == plain["returns"]
    assert first["d2"] == second["d2"] == plain["d2"]


def test_a_device_mapped_program_loads_on_two_devices(tmp_path):
    """Two fake CPU devices: the stored program is called with arguments not yet on the mesh."""
    script = (
        "import jax, jax.numpy as jnp, json, sys\n"
        "sys.path.insert(0, 'tests')\n"
        "assert jax.local_device_count() == 2\n"
        "import test_program_cache as t\n"
        "from pushjax.training import learner as lrn, program_cache as pc\n"
        "learner, (state, buf, keys) = t._toy()\n"
        "two = lambda tree: jax.tree.map(lambda x: jnp.concatenate([x, x]), tree)\n"
        "args = (two(state), two(buf), jax.random.split(jax.random.PRNGKey(1), 2))\n"
        "out = []\n"
        "for _ in range(2):\n"
        "    fn = t._program(learner, [], devices=2)\n"
        "    c = pc.compile_program(fn, args, out_like=(args[0], jnp.zeros((2, t.UPDATES, 3))), name='toy2',\n"
        "                           cache_dir=sys.argv[1], in_sharding=fn.sharding)\n"
        "    s, _ = c.call(*args)\n"
        "    out.append((c.source, [float(x) for x in jax.tree.leaves(s.q_params)[0].ravel()[:4]], \n"
        "                len(jax.tree.leaves(s.q_params)[0].sharding.device_set)))\n"
        "print(json.dumps(out))\n")
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2", JAX_PLATFORMS="cpu")
    res = subprocess.run([sys.executable, "-c", script, str(tmp_path)], env=env, capture_output=True, text=True,
                         timeout=600, cwd=os.path.dirname(os.path.dirname(__file__)))
    assert res.returncode == 0, res.stderr[-3000:]
    (src1, q1, n1), (src2, q2, n2) = json.loads(res.stdout.strip().splitlines()[-1])
    assert (src1, src2) == ("traced", "cache") and q1 == q2 and n1 == n2 == 2


def test_the_scene_digest_follows_the_object_file(tmp_path):
    """An object file outside mjcf/ reaches the key through the compiled model, not its path."""
    from pushjax.config import EnvConfig
    from pushjax.mjx_env import PushEnv
    from pushjax.scene import resolve_object_path

    xml = tmp_path / "thing.xml"
    shutil.copy(resolve_object_path("block"), xml)
    before = PushEnv(EnvConfig(impl="jax", object_xml=str(xml)), max_worlds=2).program_digest()
    again = PushEnv(EnvConfig(impl="jax", object_xml=str(xml)), max_worlds=2).program_digest()
    xml.write_text(xml.read_text().replace('size="0.04 0.025 0.02"', 'size="0.045 0.025 0.02"'))
    after = PushEnv(EnvConfig(impl="jax", object_xml=str(xml)), max_worlds=2).program_digest()
    assert before == again != after


def test_a_result_structure_that_does_not_pickle_runs_but_is_not_stored(tmp_path, monkeypatch):
    learner, args = _toy()

    def refuse(obj):
        raise pickle.PicklingError("no")
    monkeypatch.setattr(pc.pickle, "dumps", refuse)
    got = pc.compile_program(_program(learner, []), args, name="toy", parts=("p",), cache_dir=str(tmp_path))
    assert got.source == "traced (not stored: PicklingError)"
    assert not list((tmp_path / "programs").glob("toy-*"))
    assert int(got.call(*args)[0].grad_steps[0]) == UPDATES
