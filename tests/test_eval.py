"""eval.py: report schema, one-line errors with exit code 2, no partial JSON, backend parity.

Most tests call ``main(argv)`` in-process (one jax import for the file); one runs eval.py as
a subprocess to check the real exit code and stderr of the script.
"""
from __future__ import annotations

import dataclasses
import json
import pathlib
import shutil
import subprocess
import sys

import pytest

from pushjax.evaluation.cli import main

REPO = pathlib.Path(__file__).resolve().parent.parent
OBJECT_KEYS = {"success_rate": float, "mean_return": float, "final_distance_m_mean": float, "toppled": int,
               "stalled": int}


def _check_error(capsys, rc, json_path=None):
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("eval.py: error:")
    if json_path is not None:
        assert not json_path.exists()
        assert not list(json_path.parent.glob(f".{json_path.name}*")), "temporary JSON left behind"
    return err


def test_scripted_report_schema(tmp_path, capsys):
    out, js = tmp_path / "figs", tmp_path / "r.json"
    rc = main(["--policy", "scripted", "--objects", "block", "--episodes", "2", "--out", str(out),
               "--json", str(js), "--quiet"])
    assert rc == 0
    rep = json.loads(js.read_text())
    assert rep["checkpoint"] == "scripted" and rep["backend"] == "mujoco" and rep["episodes_per_object"] == 2
    block = rep["objects"]["block"]
    for key, typ in OBJECT_KEYS.items():
        assert isinstance(block[key], typ), key
    for key in ("mean_steps_success", "median_steps_success"):
        assert block[key] is None or isinstance(block[key], float)
    assert block["success_rate"] == 1.0  # the scripted pusher solves the block
    lo, hi = block["success_ci95"]   # Wilson, 2 of 2: [0.34, 1]
    assert lo == pytest.approx(0.3424, abs=1e-3) and hi == pytest.approx(1.0)
    assert 0.0 <= block["final_distance_m_mean"] < 0.02
    assert len(block["per_episode"]) == 2
    for png in ("success.png", "steps_histogram.png", "trace_scripted.png"):
        assert (out / png).stat().st_size > 1000
    out_text = capsys.readouterr().out
    assert "block" in out_text and "95% CI" in out_text and " 0.34-1.00 " in out_text


def test_scripted_pusher_with_random_targets(tmp_path, capsys, dummy_checkpoint):
    js = tmp_path / "r.json"
    assert main(["--policy", "scripted", "--randomize-target", "--objects", "block", "--episodes", "3",
                 "--no-figures", "--json", str(js), "--quiet"]) == 0
    eps = json.loads(js.read_text())["objects"]["block"]["per_episode"]
    assert json.loads(js.read_text())["objects"]["block"]["success_rate"] >= 2 / 3
    # a checkpoint's task decides its own targets: the option is refused for one
    err = _check_error(capsys, main(["--checkpoint", str(dummy_checkpoint), "--randomize-target",
                                     "--json", str(tmp_path / "x.json")]), tmp_path / "x.json")
    assert "--randomize-target" in err
    assert len(eps) == 3
    from pushjax.evaluation.cli import _load_methods
    (m,) = _load_methods(["scripted"], randomize_target=True)
    assert m.task.randomize_target and not _load_methods(["scripted"])[0].task.randomize_target


def test_checkpoint_runs_with_its_task(dummy_checkpoint, tmp_path):
    """The task settings come from the checkpoint: here a 5-step limit."""
    ck = _edit_meta(dummy_checkpoint, tmp_path / "ck", max_steps=5)
    js = tmp_path / "r.json"
    rc = main(["--checkpoint", str(ck), "--objects", "circle", "--episodes", "2",
               "--no-figures", "--json", str(js), "--quiet"])
    assert rc == 0
    rep = json.loads(js.read_text())
    assert rep["checkpoint"] == str(ck) and set(rep["objects"]) == {"circle"}
    assert rep["task"]["max_steps"] == 5
    assert all(e["steps"] <= 5 for e in rep["objects"]["circle"]["per_episode"])


def test_missing_checkpoint_subprocess(tmp_path):
    js = tmp_path / "r.json"
    p = subprocess.run([sys.executable, str(REPO / "eval.py"), "--checkpoint", str(tmp_path / "nope"),
                        "--json", str(js)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert p.stderr.strip().splitlines() == [f"eval.py: error: checkpoint {tmp_path / 'nope'} does not exist"]
    assert not js.exists()


def _edit_meta(src: pathlib.Path, dst: pathlib.Path, **changes) -> pathlib.Path:
    shutil.copytree(src, dst)
    meta = json.loads((dst / "checkpoint.json").read_text())
    for k, v in changes.items():
        if k in ("randomize_target", "max_steps", "success_margin_m"):
            meta["config"]["env"]["task"][k] = v
        else:
            meta[k] = v
    (dst / "checkpoint.json").write_text(json.dumps(meta))
    return dst


@pytest.mark.parametrize("case", ["corrupt", "action_size", "observation_size"])
def test_bad_checkpoint(case, dummy_checkpoint, tmp_path, capsys):
    if case == "corrupt":
        ck = shutil.copytree(dummy_checkpoint, tmp_path / "ck")
        (ck / "policy.msgpack").write_bytes(b"\x85\xa4trunc")
    elif case == "action_size":
        ck = _edit_meta(dummy_checkpoint, tmp_path / "ck", action_size=4)
    else:
        ck = _edit_meta(dummy_checkpoint, tmp_path / "ck", observation_size=9, randomize_target=True)
    js = tmp_path / "r.json"
    err = _check_error(capsys, main(["--checkpoint", str(ck), "--episodes", "1", "--json", str(js)]), js)
    assert str(ck) in err


BAD_OBJECTS = {
    "cylinder": ('<mujoco><worldbody><body name="object"><geom name="can" type="cylinder" size="0.03 0.02" '
                 'mass="0.3"/></body></worldbody></mujoco>', ["cylinder", "can", "mesh"]),
    "no_body": ('<mujoco><worldbody><body name="thing"><geom type="box" size="0.03 0.02 0.02"/></body>'
                '</worldbody></mujoco>', ["no body named 'object'"]),
}


@pytest.mark.parametrize("case", sorted(BAD_OBJECTS))
def test_bad_object_file(case, tmp_path, capsys):
    xml, words = BAD_OBJECTS[case]
    f = tmp_path / f"{case}.xml"
    f.write_text(xml)
    js = tmp_path / "r.json"
    err = _check_error(capsys, main(["--policy", "scripted", "--object-xml", str(f), "--json", str(js)]), js)
    for w in words:
        assert w in err


def test_unknown_object_name(tmp_path, capsys):
    js = tmp_path / "r.json"
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "donut", "--json", str(js)]), js)
    assert "donut" in err and "triangle" in err


def test_a_late_failure_writes_no_report_and_keeps_the_finished_runs(tmp_path, capsys, monkeypatch):
    """A failure after the episodes ran (here: writing figures) leaves no report JSON behind, and
    its one-line error says where the finished runs are."""
    from pushjax.evaluation import figures

    def broken(*a, **k):
        raise PermissionError(13, "Permission denied", str(tmp_path / "figs" / "success.png"))

    monkeypatch.setattr(figures, "write_all", broken)
    js = tmp_path / "r.json"
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--episodes", "1",
                                     "--out", str(tmp_path / "figs"), "--json", str(js), "--quiet"]), js)
    part = tmp_path / "r.partial.json"
    assert err.endswith(f"success.png; the 1 finished (policy, object) run is in {part}")
    assert json.loads(part.read_text())["methods"]["scripted"]["objects"]["block"]["episodes"] == 1


def test_mjx_matches_mujoco(tmp_path):
    """Same two episodes (same Table 1 draws) on C MuJoCo (float64) and MJX-Warp (float32).

    Both succeed. The trajectories agree to < 1 mm until the pusher meets the object and then
    drift apart (contact in float32 vs float64 with different solvers), so the step of success
    can differ by a few steps. Success ends the episode on the first step with d2 < 2 cm, so the
    final distance is 2 cm minus part of one control step's push; the scripted pusher's last step
    moves the object 12.4 mm on average, at most 17.5 mm (C MuJoCo, synchronized arm, 30 episodes;
    the arm before 2026-12-18: 11.4 / 18.6 mm). Observed differences on the synchronized arm: 2.2
    and 12.4 mm (steps 31 vs 29, 31 vs 31). Tolerance: 18 mm, one step's largest push: with both
    episodes ending inside 2 cm this checks little beyond success on both; the arm's own parity
    (free space, 0.05 mm, height included) is tests/test_arm_tracking.py's.
    """
    pytest.importorskip("warp")
    reports = {}
    for backend in ("mujoco", "mjx"):
        js = tmp_path / f"{backend}.json"
        argv = ["--policy", "scripted", "--objects", "block", "--episodes", "2", "--backend", backend,
                "--no-figures", "--json", str(js), "--quiet"]
        if backend == "mjx":
            argv += ["--impl", "warp"]
        assert main(argv) == 0
        reports[backend] = json.loads(js.read_text())
    assert reports["mjx"]["physics"] == "mjx-warp"
    a = reports["mujoco"]["objects"]["block"]["per_episode"]
    b = reports["mjx"]["objects"]["block"]["per_episode"]
    for ea, eb in zip(a, b):
        assert ea["success"] and eb["success"]
        assert not (ea["toppled"] or eb["toppled"] or ea["stalled"] or eb["stalled"])
        assert abs(ea["final_distance_m"] - eb["final_distance_m"]) < 0.018, (ea, eb)
        assert abs(ea["steps"] - eb["steps"]) <= 10, (ea, eb)


def test_compare_table(dummy_checkpoint, tmp_path, capsys):
    js, out = tmp_path / "r.json", tmp_path / "figs"
    rc = main(["--compare", "scripted", str(dummy_checkpoint), "--objects", "square", "--episodes", "1",
               "--out", str(out), "--json", str(js), "--quiet"])
    assert rc == 0
    rep = json.loads(js.read_text())
    assert rep["checkpoints"] == ["scripted", str(dummy_checkpoint)]
    assert set(rep["methods"]) == {"scripted", "dummy"}
    assert rep["methods"]["scripted"]["objects"]["square"]["success_rate"] == 1.0
    assert "paper Table 2 layout" in capsys.readouterr().out
    assert (out / "success.png").stat().st_size > 1000


def _render(tmp_path, name: str) -> pathlib.Path:
    """One scripted block episode rendered by eval.py --video to tmp_path / name."""
    from pushjax.evaluation.video import osmesa_available

    if not osmesa_available():
        pytest.skip("needs libosmesa6")
    path = tmp_path / name
    assert main(["--policy", "scripted", "--objects", "block", "--episodes", "1", "--video", str(path),
                 "--video-episodes", "1", "--no-figures", "--quiet"]) == 0
    return path


def test_video(tmp_path):
    v = _render(tmp_path, "v.mp4")
    cv2 = pytest.importorskip("cv2")
    cap = cv2.VideoCapture(str(v))
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) > 20
    ok, frame = cap.read()
    assert ok and frame.shape == (360, 480, 3) and frame.std() > 5


def test_gif_animation_at_half_size(tmp_path):
    from PIL import Image

    g = _render(tmp_path, "a.gif")
    im = Image.open(g)
    assert im.format == "GIF" and im.size == (240, 180) and im.n_frames > 10
    assert g.stat().st_size < 600_000


def test_video_without_osmesa_is_one_line(tmp_path):
    """No OSMesa library (simulated by hiding it from ctypes): one line saying what to install."""
    shim = tmp_path / "shim"
    shim.mkdir()
    (shim / "sitecustomize.py").write_text(
        "import ctypes.util\n_f = ctypes.util.find_library\n"
        "ctypes.util.find_library = lambda n: None if 'OSMesa' in n else _f(n)\n")
    env = {k: v for k, v in __import__("os").environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env["PYTHONPATH"] = str(shim)
    js = tmp_path / "r.json"
    p = subprocess.run([sys.executable, str(REPO / "eval.py"), "--policy", "scripted", "--video",
                        str(tmp_path / "v.mp4"), "--json", str(js)], capture_output=True, text=True,
                       env=env, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "libosmesa6" in p.stderr
    assert not js.exists()


def test_shipped_contact_checkpoint_pushes_the_block():
    """The committed checkpoints/contact policy succeeds on a few C MuJoCo block episodes."""
    import pathlib

    import jax
    import numpy as np

    from pushjax.config import EnvConfig
    from pushjax.mujoco_env import MujocoPushEnv
    from pushjax.policy import load_policy

    ckpt = pathlib.Path(__file__).resolve().parent.parent / "checkpoints" / "contact"
    pol = load_policy(ckpt)
    env = MujocoPushEnv(EnvConfig())
    wins = 0
    for i in range(3):
        obs = env.reset(jax.random.fold_in(jax.random.PRNGKey(0), i))
        for _ in range(100):
            obs, done, info = env.step(np.asarray(pol.act(obs, None)))
            if done:
                break
        wins += info.success
    assert wins == 3


def test_method_names_tell_runs_apart(tmp_path):
    from pushjax.evaluation.cli import method_name
    assert method_name(str(tmp_path / "run-a" / "final")) == "run-a/final"
    assert method_name(str(tmp_path / "run-b" / "best")) == "run-b/best"
    assert method_name(str(tmp_path / "checkpoints" / "contact")) == "contact"
    assert method_name(str(tmp_path / "run-a" / "epochs" / "012")) == "run-a/epochs/012"


def test_shipped_family_checkpoint_pushes_a_t_shape_to_random_targets():
    """checkpoints/contact_family (11 observations: the target and the object's yaw appended) on
    C MuJoCo, an evaluation-set T it never trained on, random targets."""
    import pathlib

    import jax
    import numpy as np

    from pushjax.config import MJCF_DIR, EnvConfig
    from pushjax.mujoco_env import MujocoPushEnv
    from pushjax.policy import load_policy

    ckpt = pathlib.Path(__file__).resolve().parent.parent / "checkpoints" / "contact_family"
    pol = load_policy(ckpt)
    task = pol.checkpoint.config.env.task
    assert task.observe_object_yaw and task.randomize_target and pol.checkpoint.observation_size == 11
    env = MujocoPushEnv(EnvConfig(object_xml=str(MJCF_DIR / "objects" / "eval_set" / "eval04_T.xml"), task=task))
    wins, targets = 0, set()
    for i in range(3):
        obs = env.reset(jax.random.fold_in(jax.random.PRNGKey(0), i))
        targets.add(tuple(np.round(obs[7:9], 4)))
        for _ in range(task.max_steps):
            obs, done, info = env.step(np.asarray(pol.act(obs, None)))
            if done:
                break
        wins += info.success
    assert len(targets) == 3 and wins >= 2


def test_an_existing_report_is_kept_without_overwrite(tmp_path, capsys):
    js = tmp_path / "r.json"
    js.write_text('{"earlier": true}')
    argv = ["--policy", "scripted", "--objects", "block", "--episodes", "1", "--no-figures", "--json", str(js),
            "--quiet"]
    err = _check_error(capsys, main(argv))
    assert "pass --overwrite" in err and js.read_text() == '{"earlier": true}'
    assert main([*argv, "--overwrite"]) == 0 and "objects" in json.loads(js.read_text())


def test_earlier_figures_are_kept_without_overwrite(tmp_path, capsys):
    out = tmp_path / "figs"
    out.mkdir()
    (out / "success.png").write_bytes(b"earlier")
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--episodes", "1",
                                     "--out", str(out), "--quiet"]))
    assert "holds the figures of an earlier evaluation" in err and (out / "success.png").read_bytes() == b"earlier"


def test_video_with_a_bad_suffix_creates_nothing(tmp_path, capsys):
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--episodes", "1",
                                     "--no-figures", "--video", str(tmp_path / "new" / "v.txt")]))
    if "OSMesa" in err:
        pytest.skip("no offscreen rendering here (--video is refused before its file name is read)")
    assert ".mp4 or .gif" in err and not (tmp_path / "new").exists()


def test_an_infinite_mass_range_is_refused(capsys):
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--mass-range", "0.1", "inf"]))
    assert "--mass-range" in err


def test_stalled_means_a_time_out_with_the_object_at_rest():
    import numpy as np

    from pushjax.evaluation.runner import STALL_MOVE_M, STALL_STEPS, stalled
    T = 100
    rest = np.zeros((T + 1, 2))
    assert stalled(rest, T, ended_early=False)
    assert not stalled(rest, T, ended_early=True)            # success / failure ended it
    assert not stalled(rest, STALL_STEPS - 1, ended_early=False)
    moving = rest.copy()
    moving[:, 0] = np.linspace(0.0, 0.2, T + 1)              # still pushing when time ran out
    assert not stalled(moving, T, ended_early=False)
    settled = rest.copy()
    settled[: T - STALL_STEPS, 0] = -0.05                    # moved, then at rest for the last second
    assert stalled(settled, T, ended_early=False)
    settled[T - STALL_STEPS, 0] = -1.5 * STALL_MOVE_M        # ... moving at the window's start
    assert not stalled(settled, T, ended_early=False)


class _StillPolicy:
    """Sends zero actions: the pusher stays at its start, the object never moves."""

    def act(self, obs, target=None):
        import numpy as np
        return np.zeros(3)

    def act_batch(self, obs, target):
        import jax.numpy as jnp
        return jnp.zeros((obs.shape[0], 3), obs.dtype)


def test_a_policy_that_does_nothing_times_out_stalled_on_both_runners():
    pytest.importorskip("warp")
    from pushjax.config import EnvConfig, TaskConfig
    from pushjax.evaluation.runner import MjxRunner, MujocoRunner, summarize
    cfg = EnvConfig(task=TaskConfig(max_steps=25))
    for runner in (MujocoRunner(), MjxRunner(impl="warp")):
        r = summarize(runner.run(_StillPolicy(), cfg, seed=0, episodes=2, trace_episodes=0))
        assert (r["successes"], r["stalled"], r["toppled"]) == (0, 2, 0), type(runner).__name__


def test_compare_names_the_checkpoint_with_the_highest_lowest_success(capsys):
    """Choosing among checkpoints (RUN/epochs/*) on held-out shapes: the worst shape decides,
    the mean breaks ties."""
    from pushjax.config import TaskConfig
    from pushjax.evaluation.cli import Method, print_report

    def summary(rates):
        return {o: {"success_rate": r, "mean_steps_success": 30.0, "median_steps_success": 30.0,
                    "final_distance_m_mean": 0.01, "mean_return": 0.0, "toppled": 0, "stalled": 0, "nonfinite": 0}
                for o, r in zip(("a", "b", "c"), rates)}
    methods = [Method(n, n, None, TaskConfig()) for n in ("e1", "e2", "e3")]
    summaries = {"e1": summary([1.0, 1.0, 0.5]), "e2": summary([0.9, 0.8, 0.8]), "e3": summary([0.8, 0.8, 0.8])}
    print_report(methods, summaries, episodes=10, physics="mujoco")
    out = capsys.readouterr().out
    assert "highest lowest success: e2 (0.80; mean 0.833)" in out
    assert [line.split()[1:] for line in out.splitlines() if line.startswith("lowest")] == [["0.50", "0.80", "0.80"]]


@pytest.mark.parametrize("name", ["contact_family_anyyaw", "contact_family_ft30", "contact_family_anywhere",
                                  "contact_family_anywhere_ft2", "contact_family_sync"])
def test_shipped_any_yaw_checkpoint_pushes_from_turned_starts(name):
    """checkpoints/contact_family_anyyaw and its fine-tunes contact_family_ft30, contact_family_anywhere
    and contact_family_anywhere_ft2 (all trained with --object-yaw-range -pi pi) on C MuJoCo: the
    block started 2-3 rad from Table 1's yaws, random targets (BENCHMARKS.md: the Table 1 policy
    scores 0.30 on the block from any start yaw)."""
    import pathlib

    import jax
    import numpy as np

    from pushjax.config import EnvConfig, RandomizationConfig
    from pushjax.mujoco_env import MujocoPushEnv
    from pushjax.policy import load_policy

    pol = load_policy(pathlib.Path(__file__).resolve().parent.parent / "checkpoints" / name)
    task = pol.checkpoint.config.env.task.for_evaluation()  # judged at 2 cm (contact_family_anywhere: 1.5 in training)
    assert pol.checkpoint.config.env.randomization.object_yaw_range_rad == (-3.1416, 3.1416)
    env = MujocoPushEnv(EnvConfig(task=task, randomization=RandomizationConfig(object_yaw_range_rad=(2.0, 3.0))))
    wins = 0
    for i in range(3):
        obs = env.reset(jax.random.fold_in(jax.random.PRNGKey(0), i))
        assert abs(float(env.view().object_yaw)) > 1.9
        for _ in range(task.max_steps):
            obs, done, info = env.step(np.asarray(pol.act(obs, None)))
            if done:
                break
        wins += info.success
    assert wins >= 2


@pytest.mark.parametrize("lo,hi", [("0.5", "-0.5"), ("-4", "4"), ("0", "nan")])
def test_a_bad_yaw_range_is_refused(capsys, lo, hi):
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--yaw-range", lo, hi]))
    assert "--yaw-range takes LO HI" in err


def test_yaw_range_sets_only_the_start_yaw():
    import argparse

    from pushjax.config import RandomizationConfig, TaskConfig
    from pushjax.evaluation.cli import ObjectSpec, _env_config
    args = argparse.Namespace(mass_range=None, friction_range=None, randomize_physics=False,
                              yaw_range=[-3.1416, 3.1416], pusher_start_anywhere=None)
    cfg = _env_config(ObjectSpec("box", str(REPO / "mjcf/objects/eval_set/eval00_box.xml")), TaskConfig(), args)
    assert cfg.randomization.object_yaw_range_rad == (-3.1416, 3.1416)
    assert cfg.randomization.randomize_physics is False          # a file's mass and friction stay its own
    assert cfg.randomization.mass_range_kg == RandomizationConfig().mass_range_kg


def test_yaw_range_turns_the_evaluated_objects_and_is_reported(tmp_path):
    reps = {}
    for name, extra in (("table1", []), ("turned", ["--yaw-range", "1.2", "1.2"])):
        js = tmp_path / f"{name}.json"
        assert main(["--policy", "scripted", "--objects", "square", "--episodes", "1", "--no-figures",
                     "--json", str(js), "--quiet", *extra]) == 0
        reps[name] = json.loads(js.read_text())
    assert reps["table1"]["ranges"] == {} and reps["turned"]["ranges"] == {"object_yaw_range_rad": [1.2, 1.2]}
    ep = {k: r["objects"]["square"]["per_episode"][0] for k, r in reps.items()}
    assert ep["table1"]["return"] != pytest.approx(ep["turned"]["return"], abs=1e-3)


def _stop_on_run(monkeypatch, exc, n=2):
    """MujocoRunner.run raises ``exc`` on its ``n``-th (policy, object) run."""
    from pushjax.evaluation import runner as R

    real, calls = R.MujocoRunner.run, []

    def run(self, *a, **k):
        calls.append(k.get("object_name"))
        if len(calls) == n:
            raise exc
        return real(self, *a, **k)

    monkeypatch.setattr(R.MujocoRunner, "run", run)


def test_an_interrupted_evaluation_keeps_the_finished_runs(tmp_path, capsys, monkeypatch):
    from pushjax.cli_args import EXIT_INTERRUPTED

    _stop_on_run(monkeypatch, KeyboardInterrupt())
    js = tmp_path / "r.json"
    rc = main(["--compare", "scripted", "scripted", "--objects", "block", "--episodes", "2", "--json", str(js),
               "--no-figures", "--quiet"])
    assert rc == EXIT_INTERRUPTED and not js.exists()
    part = tmp_path / "r.partial.json"
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"eval.py: interrupted; the 1 finished (policy, object) run is in {part}"]
    rep = json.loads(part.read_text())
    assert rep["partial"] and (rep["runs_done"], rep["runs_total"]) == (1, 2)
    assert rep["checkpoints"] == ["scripted", "scripted"] and rep["backend"] == "mujoco"
    block = rep["methods"]["scripted"]["objects"]["block"]
    assert block["episodes"] == 2 and len(block["per_episode"]) == 2 and block["success_rate"] == 1.0


def test_an_evaluation_interrupted_in_its_first_run_says_nothing_was_written(tmp_path, capsys, monkeypatch):
    _stop_on_run(monkeypatch, KeyboardInterrupt(), n=1)
    main(["--policy", "scripted", "--objects", "block", "--episodes", "1", "--out", str(tmp_path), "--quiet"])
    assert capsys.readouterr().err.strip().splitlines() == ["eval.py: interrupted; no report written"]
    assert not (tmp_path / "partial.json").exists()


def test_a_crashed_evaluation_keeps_the_finished_runs_in_the_figures_directory(tmp_path, monkeypatch):
    _stop_on_run(monkeypatch, RuntimeError("LLVM compilation error: Cannot allocate memory"))
    out = tmp_path / "figs"
    with pytest.raises(RuntimeError, match="LLVM") as e:
        main(["--policy", "scripted", "--objects", "block", "square", "--episodes", "1", "--out", str(out), "--quiet"])
    assert e.value.__notes__ == [f"the 1 finished (policy, object) run is in {out / 'partial.json'}"]
    assert list(json.loads((out / "partial.json").read_text())["methods"]["scripted"]["objects"]) == ["block"]


def test_an_earlier_partial_file_is_kept_without_overwrite(tmp_path, capsys):
    part = tmp_path / "r.partial.json"
    part.write_text('{"partial": true}')
    js = tmp_path / "r.json"
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--episodes", "1",
                                     "--json", str(js), "--no-figures", "--quiet"]), js)
    assert "earlier, interrupted evaluation" in err and "--overwrite" in err
    assert part.read_text() == '{"partial": true}'


def test_a_json_gz_report_is_gzip_compressed_and_its_partial_file_is_plain(tmp_path, monkeypatch):
    from pushjax.atomic import read_json
    from pushjax.evaluation import cli

    written, first_bytes, write = [], [], cli.write_partial

    def spy(path, *a):
        written.append(path)
        n = write(path, *a)
        first_bytes.append(path.read_bytes()[:1])
        return n

    monkeypatch.setattr(cli, "write_partial", spy)
    js = tmp_path / "r.json.gz"
    assert main(["--policy", "scripted", "--objects", "block", "--episodes", "1", "--quiet",
                 "--json", str(js), "--no-figures"]) == 0
    assert js.read_bytes()[:2] == b"\x1f\x8b"
    assert read_json(js)["objects"]["block"]["episodes"] == 1
    assert written == [tmp_path / "r.partial.json"] and first_bytes == [b"{"]  # the partial file is plain JSON


@pytest.mark.parametrize("name", ["r.json", "r.json.gz", "r.JSON.GZ"])
def test_the_partial_file_sits_beside_the_report_without_its_suffixes(tmp_path, name):
    from pushjax.evaluation.cli import partial_path

    assert partial_path(tmp_path / name, tmp_path / "figs") == tmp_path / "r.partial.json"


@pytest.mark.parametrize("where", ["json", "out", "neither"])
def test_a_finished_evaluation_removes_its_partial_file(tmp_path, monkeypatch, where):
    from pushjax.evaluation import cli

    written, write = [], cli.write_partial
    monkeypatch.setattr(cli, "write_partial", lambda path, *a: written.append(path) or write(path, *a))
    js, out = tmp_path / "r.json", tmp_path / "figs"
    argv = {"json": ["--json", str(js), "--no-figures"], "out": ["--out", str(out)], "neither": ["--no-figures"]}
    assert main(["--policy", "scripted", "--objects", "block", "square", "--episodes", "1", "--quiet",
                 *argv[where]]) == 0
    expected = {"json": tmp_path / "r.partial.json", "out": out / "partial.json", "neither": None}[where]
    assert written == ([] if expected is None else [expected, expected])  # after each of the two runs
    assert not any(tmp_path.rglob("*partial.json"))


@pytest.mark.parametrize("flag", [False, True])
def test_the_report_says_which_objects_kept_their_files_physics(tmp_path, capsys, flag):
    # Reports of object files with and without --randomize-physics once read the same (NOTES.md,
    # eighteenth session): the heading and the JSON now say which objects kept their own physics.
    f = REPO / "mjcf/objects/eval_set/eval00_box.xml"
    js = tmp_path / "r.json"
    argv = ["--policy", "scripted", "--objects", "block", "--object-xml", str(f), "--episodes", "1",
            "--json", str(js), "--no-figures", "--quiet"]
    assert main(argv + (["--randomize-physics"] if flag else [])) == 0
    rep, out = json.loads(js.read_text()), capsys.readouterr().out
    assert rep["randomize_physics"] is flag
    assert rep["fixed_physics_objects"] == ([] if flag else ["eval00_box"])
    assert ("every object file at its own mass and friction" in out) is (not flag)


def test_max_steps_sets_every_episodes_step_limit_and_is_reported(tmp_path, capsys):
    # The scripted pusher starts ~25 cm from the block: 4 control steps of <= 2 cm cannot succeed,
    # so every episode must end by the new limit, not the policy's own 100.
    js = tmp_path / "r.json"
    assert main(["--policy", "scripted", "--objects", "block", "--episodes", "2", "--max-steps", "4",
                 "--json", str(js), "--no-figures", "--quiet"]) == 0
    rep, out = json.loads(js.read_text()), capsys.readouterr().out
    assert [e["steps"] for e in rep["objects"]["block"]["per_episode"]] == [4, 4]
    assert rep["task"]["max_steps"] == 4 and rep["max_steps_override"] == 4 and rep["policy_max_steps"] == 100
    assert "step limit 4 control steps" in out


def test_without_max_steps_each_policy_keeps_its_own_limit(tmp_path):
    js = tmp_path / "r.json"
    assert main(["--policy", "scripted", "--objects", "block", "--episodes", "1", "--json", str(js),
                 "--no-figures", "--quiet"]) == 0
    rep = json.loads(js.read_text())
    assert rep["task"]["max_steps"] == 100 and rep["max_steps_override"] is None and rep["policy_max_steps"] == 100


def test_arm_profile_and_pusher_height_overrides_reach_the_run_and_are_reported(tmp_path, capsys):
    js = tmp_path / "r.json"
    assert main(["--policy", "scripted", "--objects", "block", "--episodes", "1", "--servo-profile",
                 "velocity_acceleration", "--pusher-height", "0.008", "--json", str(js), "--no-figures",
                 "--quiet"]) == 0
    rep, out = json.loads(js.read_text()), capsys.readouterr().out
    assert rep["task"]["servo_profile"] == "velocity_acceleration" and rep["task"]["pusher_height_m"] == 0.008
    assert rep["servo_profile_override"] == "velocity_acceleration" and rep["pusher_height_override_m"] == 0.008
    assert rep["policy_servo_profile"] == "synchronized" and rep["policy_pusher_height_m"] == 0.015  # its own
    assert "arm velocity_acceleration (--servo-profile)" in out and "pusher at 0.8 cm (--pusher-height)" in out


def test_without_overrides_a_policy_keeps_its_own_arm_and_height(dummy_checkpoint):
    from pushjax.evaluation.cli import _load_methods, with_task_overrides
    (m,) = _load_methods([str(dummy_checkpoint)])
    assert with_task_overrides([m])[0].task == m.task
    (o,) = with_task_overrides([m], servo_profile="step", pusher_height_m=0.01)
    assert (o.task.servo_profile, o.task.pusher_height_m) == ("step", 0.01)
    assert dataclasses.replace(o.task, servo_profile=m.task.servo_profile, pusher_height_m=m.task.pusher_height_m) == m.task


@pytest.mark.parametrize("h", ["0.001", "0.05", "nan"])
def test_a_pusher_height_off_the_range_is_refused(capsys, h):
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--pusher-height", h]))
    assert "--pusher-height" in err and "0.003-0.03 m" in err


@pytest.mark.parametrize("n", ["0", "-5"])
def test_a_step_limit_below_one_is_refused(capsys, n):
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--max-steps", n]))
    assert "--max-steps" in err


def test_pusher_start_anywhere_reaches_the_evaluation_environment():
    import argparse

    from pushjax.config import TaskConfig
    from pushjax.evaluation.cli import ObjectSpec, _env_config, _ranges
    args = argparse.Namespace(mass_range=None, friction_range=None, randomize_physics=False, yaw_range=None,
                              pusher_start_anywhere=0.25)
    cfg = _env_config(ObjectSpec("block"), TaskConfig(), args)
    assert cfg.randomization.pusher_start_anywhere_fraction == 0.25
    assert _ranges(argparse.Namespace(**{**vars(args), "pusher_start_anywhere": 0.0})) == {}  # 0: the task's start


def test_pusher_start_anywhere_is_reported(tmp_path, capsys):
    js = tmp_path / "any.json"
    assert main(["--policy", "scripted", "--objects", "square", "--episodes", "2", "--no-figures",
                 "--json", str(js), "--quiet", "--pusher-start-anywhere", "0.125"]) == 0
    assert "pusher start anywhere in 12.5% of episodes" in capsys.readouterr().out
    rep = json.loads(js.read_text())
    assert rep["ranges"] == {"pusher_start_anywhere_fraction": 0.125}


@pytest.mark.parametrize("bad", ["-0.1", "1.5", "nan"])
def test_a_bad_pusher_start_fraction_is_refused(capsys, bad):
    err = _check_error(capsys, main(["--policy", "scripted", "--objects", "block", "--pusher-start-anywhere", bad]))
    assert "--pusher-start-anywhere takes the fraction" in err


def test_a_training_success_margin_does_not_judge_the_evaluation(dummy_checkpoint, tmp_path, monkeypatch):
    # A policy trained to end episodes within 2 cm - 5 mm is still judged at the 2 cm radius:
    # every environment eval.py builds for it has no margin, and the report says both.
    from pushjax.evaluation import runner
    from pushjax.evaluation.cli import _load_methods

    ck = _edit_meta(dummy_checkpoint, tmp_path / "ck", success_margin_m=0.005)
    (m,) = _load_methods([str(ck)])
    assert m.task.success_margin_m == 0.0 and m.policy.task.success_margin_m == 0.005
    built, make_env = [], runner.MujocoRunner.make_env
    monkeypatch.setattr(runner.MujocoRunner, "make_env",
                        lambda self, cfg: built.append(cfg.task.success_margin_m) or make_env(self, cfg))
    js = tmp_path / "r.json"
    assert main(["--checkpoint", str(ck), "--objects", "block", "--episodes", "1", "--no-figures",
                 "--json", str(js), "--quiet"]) == 0
    rep = json.loads(js.read_text())
    assert built == [0.0]
    assert rep["task"]["success_margin_m"] == 0.0 and rep["policy_success_margin_m"] == 0.005


def test_the_synchronized_arm_checkpoint_runs_on_its_own_arm_and_height():
    """checkpoints/contact_family_sync was trained on the synchronized arm with the pusher at 8 mm;
    every evaluation and deployment of it runs there unless told otherwise."""
    from pushjax.policy import load_policy
    task = load_policy(REPO / "checkpoints" / "contact_family_sync").task
    assert (task.servo_profile, task.pusher_height_m) == ("synchronized", 0.008)
    assert load_policy(REPO / "checkpoints" / "contact_family_anywhere_ft2").task.servo_profile == "velocity_acceleration"


@pytest.mark.parametrize("name", ["contact_family_anywhere", "contact_family_anywhere_ft2", "contact_family_sync"])
def test_shipped_anywhere_checkpoint_pushes_from_starts_anywhere(name):
    """checkpoints/contact_family_anywhere and its fine-tune contact_family_anywhere_ft2 (half their
    training starts anywhere, a 1.5 cm training radius) push a T home from pushers started anywhere
    in the workspace, judged at 2 cm (contact_family_ft30, trained from home starts only: 0.57 on
    eval04_T from anywhere, BENCHMARKS.md)."""
    import jax
    import numpy as np

    from pushjax.config import EnvConfig, RandomizationConfig
    from pushjax.mujoco_env import MujocoPushEnv
    from pushjax.policy import load_policy

    pol = load_policy(REPO / "checkpoints" / name)
    cfg = pol.checkpoint.config
    assert cfg.env.randomization.pusher_start_anywhere_fraction == 0.5 and cfg.env.task.success_margin_m == 0.005
    task = cfg.env.task.for_evaluation()
    env = MujocoPushEnv(EnvConfig(object_name="eval04_T", object_xml=str(REPO / "mjcf/objects/eval_set/eval04_T.xml"),
                                  task=task, randomization=RandomizationConfig(pusher_start_anywhere_fraction=1.0)))
    wins, finals = 0, []
    for i in range(8):
        obs = env.reset(jax.random.fold_in(jax.random.PRNGKey(0), i))
        for _ in range(task.max_steps):
            obs, done, info = env.step(np.asarray(pol.act(obs, None)))
            if done:
                break
        wins += info.success
        finals.append(info.d2)
    assert wins >= 6, finals  # contact_family_anywhere: 7 of 8 when written; contact_family_ft30 wins 3
