"""bench/paired_success.py: two eval.py reports of the same episodes, paired episode by episode."""
import importlib.util
import json
import pathlib

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "paired_success", pathlib.Path(__file__).resolve().parent.parent / "bench" / "paired_success.py")
paired = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(paired)


def _report(successes, seed=0, **extra):
    eps = [{"success": s} for s in successes]
    obj = {"success_rate": sum(successes) / len(successes), "stalled": len(successes) - sum(successes),
           "per_episode": eps}
    return {"seed": seed, "episodes_per_object": len(successes), "objects": {"T": obj}, **extra}


def test_discordant_episodes_are_counted_per_side():
    base = _report([True, True, False, False, True])
    new = _report([True, False, True, True, True])
    (row,) = paired.paired_rows(base, new)
    assert (row["only_new"], row["only_base"]) == (2, 1)


def test_reports_of_different_episodes_are_refused():
    with pytest.raises(paired.ReportError, match="seed"):
        paired.paired_rows(_report([True]), _report([True], seed=1))


def test_a_setting_only_one_report_records_is_named_not_refused():
    base = _report([True, False])
    new = _report([True, True], randomize_physics=True)
    assert paired.unchecked_keys(base, new) == ["randomize_physics"]
    assert paired.paired_rows(base, new)[0]["only_new"] == 1


def test_a_compare_report_gives_a_one_line_error(tmp_path, capsys):
    f = tmp_path / "r.json"
    f.write_text(json.dumps({"compare": True, "methods": {}}))
    with pytest.raises(SystemExit) as exc:
        paired.main([str(f), str(f)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "single-policy" in err[-1] and "Traceback" not in "".join(err)


def test_a_missing_file_gives_a_one_line_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        paired.main([str(tmp_path / "none.json"), str(tmp_path / "none.json")])
    assert "cannot read" in capsys.readouterr().err
