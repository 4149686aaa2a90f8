"""The shared command-line arguments mean the same in train.py, eval.py and python -m pushjax.real."""
from __future__ import annotations

import pytest

from pushjax import cli_args


def _parsers():
    import train
    from pushjax.evaluation.cli import build_parser
    from pushjax.real.cli import _parser
    deploy = _parser()
    sub = next(a for a in deploy._actions if a.dest == "command").choices
    return {"train": train.parser(), "eval": build_parser(), "deploy run": sub["run"],
            "deploy calibrate": sub["calibrate"]}


def test_every_command_uses_the_shared_parser():
    for name, p in _parsers().items():
        assert isinstance(p, cli_args.Parser) and p.allow_abbrev is False, name


@pytest.mark.parametrize("name", ["train", "eval", "deploy run", "deploy calibrate"])
def test_an_abbreviation_is_a_one_line_usage_error(name, capsys):
    p = _parsers()[name]
    with pytest.raises(SystemExit) as e:
        p.parse_args(["--se", "1"])  # were abbreviations on: --seed
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == cli_args.EXIT_USAGE == 2 and len(err) == 1 and err[0].endswith("(see --help)")


def test_seed_object_and_out_parse_the_same_everywhere(tmp_path):
    parsers = _parsers()
    for name in ("train", "deploy run"):
        a = parsers[name].parse_args(["--seed", "7", "--object", "triangle", "--out", str(tmp_path)])
        assert (a.seed, a.object, a.out) == (7, "triangle", tmp_path), name
    a = parsers["eval"].parse_args(["--seed", "7", "--out", str(tmp_path)])
    assert (a.seed, a.out) == (7, tmp_path)


def test_deploy_takes_a_training_run_directory_as_checkpoint(dummy_checkpoint, tmp_path, capsys):
    import shutil

    from pushjax.real.cli import _task_and_policy
    run = tmp_path / "run"
    shutil.copytree(dummy_checkpoint, run / "best")
    task, policy, _ = _task_and_policy(str(run))
    assert f"using {run / 'best'}" in capsys.readouterr().err and task.observation_size == 7
