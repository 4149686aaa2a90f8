"""What a newcomer runs into first: misspelt options, --print-config, Ctrl-C in train.py, and
``eval.py --checkpoint RUN`` for a training run directory."""
from __future__ import annotations

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent


def _one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# --- 1. no abbreviations --------------------------------------------------------------------

def test_train_refuses_an_abbreviated_option(capsys):
    import train

    with pytest.raises(SystemExit) as e:  # --print-config: were it accepted, nothing would train
        train.main(["--num-env", "64", "--print-config"])
    assert e.value.code == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "--num-env" in line and "unrecognized" in line


def test_train_still_takes_full_options_and_aliases():
    import train

    args = train.parser().parse_args(["--num-envs", "64", "--lr", "3e-4"])
    assert (args.num_envs, args.learning_rate) == (64, 3e-4)


def test_eval_refuses_an_abbreviated_option(capsys):
    from pushjax.evaluation.cli import main

    # An unknown object: were --episode accepted, the run would stop at once on that instead.
    assert main(["--policy", "scripted", "--episode", "3", "--objects", "nothing"]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert line.startswith("eval.py: error:") and "--episode" in line


# --- 2. --print-config ----------------------------------------------------------------------

def test_print_config_shows_the_preset_with_overrides_and_imports_no_jax():
    code = ("import json, sys, train\n"
            "rc = train.main(['--preset', 'fast', '--seed', '3', '--print-config'])\n"
            "assert 'jax' not in sys.modules and 'mujoco' not in sys.modules, 'heavy import'\n"
            "sys.exit(rc)\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    cfg = json.loads(p.stdout)
    assert (cfg["num_envs"], cfg["seed"], cfg["total_steps"], cfg["epochs"]) == (256, 3, 600_000, 15)
    assert cfg["sac"]["hidden_sizes"] == [128, 128] and cfg["sac"]["grad_updates_per_step"] == 32
    assert cfg["env"]["task"]["success_bonus"] == 50.0 and cfg["env"]["task"]["reward"] == "contact"


def test_print_config_is_the_dict_that_runs_record(capsys):
    import train
    from pushjax.config import to_dict, train_config_from_dict

    argv = ["--preset", "smoke", "--reward", "baseline", "--alpha", "auto", "--max-steps", "80"]
    assert train.main(argv + ["--print-config"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(json.dumps(to_dict(train.build_config(train.parser().parse_args(argv)))))
    cfg = train_config_from_dict(printed)  # what checkpoints do with it
    assert cfg.sac.alpha is None and cfg.env.task.max_steps == 80 and cfg.num_envs == 16


def test_print_config_reports_a_bad_configuration_in_one_line(capsys):
    import train

    assert train.main(["--total-steps", "3", "--epochs", "5", "--print-config"]) == 2
    assert "--total-steps (3) must be >= --epochs (5)" in _one_line_error(capsys.readouterr().err)


def test_print_config_of_a_resumed_run_is_the_runs_own(dummy_checkpoint, tmp_path, capsys):
    import train

    run = tmp_path / "run"
    shutil.copytree(dummy_checkpoint, run / "last")
    assert train.main(["--resume", str(run), "--total-steps", "6000000", "--print-config"]) == 0
    cfg = json.loads(capsys.readouterr().out)
    assert cfg["total_steps"] == 6_000_000 and cfg["num_envs"] == 64  # extended; the rest is the run's
    assert not (run / "config.json").exists()  # nothing was started


# --- 3. Ctrl-C ------------------------------------------------------------------------------

def test_interrupt_message_says_how_to_resume_when_there_is_a_checkpoint(dummy_checkpoint, tmp_path):
    import train

    run = tmp_path / "run"
    assert "nothing to resume" in train.interrupt_message(run)
    shutil.copytree(dummy_checkpoint, run / "last")
    assert train.interrupt_message(run) == f"interrupted: resume with python train.py --resume {run}"


def test_interrupt_watch_exits_130_while_the_main_thread_is_busy(dummy_checkpoint, tmp_path):
    """The main thread sits in a C call (time.sleep stands in for a compiled JAX step)."""
    run = tmp_path / "run"
    shutil.copytree(dummy_checkpoint, run / "last")
    code = ("import sys, time, train\n"
            f"w = train.InterruptWatch().install(); w.set_run_dir(train.pathlib.Path({str(run)!r}))\n"
            "print('ready', flush=True); time.sleep(60)\n")
    p = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        p.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        rc = p.wait(timeout=5)
        assert time.monotonic() - t0 < 5
    finally:
        if p.poll() is None:
            p.kill()
    assert rc == 130
    assert f"resume with python train.py --resume {run}" in p.stderr.read()


@pytest.mark.slow
def test_ctrl_c_ends_a_training_run_within_5_s(tmp_path):
    """A real smoke run, stopped while it compiles (about 15 s). Measured by hand as well: a
    SIGINT after its first checkpoint (minutes in) used to hang for more than 40 s; now the
    process is gone in 0.1 s with the resume hint."""
    out = tmp_path / "run"
    err_path = tmp_path / "stderr.txt"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    with err_path.open("w") as err:
        p = subprocess.Popen([sys.executable, "train.py", "--preset", "smoke", "--impl", "warp", "--quiet",
                              "--out", str(out)], cwd=REPO, stdout=subprocess.DEVNULL, stderr=err, env=env)
    try:
        deadline = time.monotonic() + 180
        while not (out / "config.json").exists():
            assert p.poll() is None, err_path.read_text()
            assert time.monotonic() < deadline, "train.py did not start its run in 180 s"
            time.sleep(0.2)
        # Into building the environment and compiling, where a KeyboardInterrupt used to end
        # in a segfault (and, during training, in a hang).
        time.sleep(10)
        assert p.poll() is None, err_path.read_text()
        p.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        rc = p.wait(timeout=5)
        waited = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    stderr = err_path.read_text()
    assert rc == 130 and waited < 5, stderr
    assert "Traceback" not in stderr
    if (out / "last" / "checkpoint.json").exists():
        assert f"resume with python train.py --resume {out}" in stderr
    else:  # stopped before its first checkpoint: --resume would fail, so it is not suggested
        assert f"interrupted before the first checkpoint of {out}: nothing to resume" in stderr


# --- 4. eval.py --checkpoint RUN ------------------------------------------------------------

def _run_dir(dummy_checkpoint, tmp_path, subdirs) -> pathlib.Path:
    """A training run directory holding copies of the dummy checkpoint (5-step episodes),
    ``best`` with success 0.5 at epoch 3."""
    run = tmp_path / "run"
    for sub in subdirs:
        d = shutil.copytree(dummy_checkpoint, run / sub)
        meta = json.loads((d / "checkpoint.json").read_text())
        meta["config"]["env"]["task"]["max_steps"] = 5
        if sub == "best":
            meta.update(success_rate=0.5, epoch=3, env_steps=60_000)
        (d / "checkpoint.json").write_text(json.dumps(meta))
    (run / "metrics.jsonl").write_text('{"epoch": 0}\n')
    return run


def test_eval_takes_a_run_directory_and_uses_its_best_checkpoint(dummy_checkpoint, tmp_path, capsys):
    from pushjax.evaluation.cli import main

    run = _run_dir(dummy_checkpoint, tmp_path, ("final", "best", "last"))
    js = tmp_path / "r.json"
    rc = main(["--checkpoint", str(run), "--objects", "circle", "--episodes", "1", "--no-figures",
               "--json", str(js), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert f"using {run / 'best'} (best evaluation: success 0.50 at epoch 3, 60,000 env steps)" in err.splitlines()
    rep = json.loads(js.read_text())
    assert rep["checkpoint"] == str(run / "best") and rep["method"] == "run/best"


def test_a_run_without_best_falls_back_to_final_then_last(dummy_checkpoint, tmp_path, capsys):
    from pushjax.cli_args import resolve_checkpoint

    run = _run_dir(dummy_checkpoint, tmp_path, ("final", "last"))
    assert resolve_checkpoint(str(run)) == str(run / "final")
    assert f"using {run / 'final'} (end of training: " in capsys.readouterr().err
    shutil.rmtree(run / "final")
    assert resolve_checkpoint(str(run)) == str(run / "last")
    assert resolve_checkpoint(str(run / "last")) == str(run / "last")  # a checkpoint is itself


def test_a_directory_that_is_neither_gets_a_one_line_error(tmp_path, capsys):
    from pushjax.evaluation.cli import main

    d = tmp_path / "somewhere"
    (d / "tensorboard").mkdir(parents=True)
    js = tmp_path / "r.json"
    assert main(["--checkpoint", str(d), "--json", str(js)]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert line.startswith(f"eval.py: error: {d} is neither a checkpoint")
    assert line.endswith("pass RUN/final or RUN/best") and not js.exists()
