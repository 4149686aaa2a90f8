"""bench/paired_success.py: two eval.py reports of the same episodes, paired episode by episode.
The reports here are a shipped eval.py report (its real layout) with fields changed."""
import copy
import json

import pytest
from bench_scripts import SHIPPED_REPORT as SHIPPED
from bench_scripts import load_script

paired = load_script("paired_success")


@pytest.fixture(scope="module")
def real():
    return paired.load_report(str(SHIPPED))


def _with(report, successes):
    """The report reduced to eval09_T with these per-episode outcomes."""
    r = copy.deepcopy(report)
    obj = r["objects"]["eval09_T"]
    obj["per_episode"] = [{**e, "success": s} for e, s in zip(obj["per_episode"], successes)]
    r["objects"] = {"eval09_T": obj}
    return r


def test_discordant_episodes_are_counted_per_side(real):
    base = _with(real, [True, True, False, False, True])
    new = _with(real, [True, False, True, True, True])
    (row,) = paired.paired_rows(base, new)
    assert (row["only_new"], row["only_base"]) == (2, 1)


def test_a_report_paired_with_itself_has_no_discordant_episode(real):
    rows = paired.paired_rows(real, real)
    assert len(rows) == len(real["objects"]) and all(r["only_new"] == r["only_base"] == 0 for r in rows)


@pytest.mark.parametrize("change", [
    lambda r: r.update(seed=1),
    lambda r: r["task"].update(randomize_target=not r["task"]["randomize_target"]),
    lambda r: r["task"].update(target_y_range_m=[-0.2, -0.1]),
    lambda r: r["task"].update(max_steps=200),
    lambda r: r.update(backend="mjx"),
    lambda r: r.update(ranges={"pusher_start_anywhere_fraction": 1.0}),
])
def test_reports_of_different_episodes_are_refused(real, change):
    other = copy.deepcopy(real)
    change(other)
    with pytest.raises(paired.ReportError, match="different episodes"):
        paired.paired_rows(real, other)


def test_a_different_reward_still_pairs(real):
    other = copy.deepcopy(real)
    other["task"].update(reward="baseline", reach_shaping_per_m=20.0, observe_object_yaw=False)
    assert paired.paired_rows(real, other)


def test_another_arm_or_pusher_height_still_pairs(real):
    """eval.py --servo-profile / --pusher-height play the same draws on another arm."""
    other = copy.deepcopy(real)
    other["task"].update(servo_profile="step", pusher_height_m=real["task"]["pusher_height_m"] / 2)
    assert paired.paired_rows(real, other)


def test_a_setting_neither_report_records_is_named_unchecked(real):
    old = copy.deepcopy(real)
    del old["randomize_physics"]
    assert "randomize_physics" in paired.unchecked_keys(old, old)
    assert paired.unchecked_keys(real, real) == []


def test_a_report_without_stall_counts_pairs_with_a_dash(real, capsys, tmp_path):
    old = copy.deepcopy(real)
    for obj in old["objects"].values():
        del obj["stalled"]
    (tmp_path / "old.json").write_text(json.dumps(old))
    assert paired.main([str(tmp_path / "old.json"), str(SHIPPED)]) == 0
    assert f"-/{real['objects']['eval09_T']['stalled']}" in capsys.readouterr().out


def test_unequal_episode_counts_are_refused(real):
    short = copy.deepcopy(real)
    short["objects"]["eval09_T"]["per_episode"] = short["objects"]["eval09_T"]["per_episode"][:10]
    with pytest.raises(paired.ReportError, match="episodes"):
        paired.paired_rows(real, short)


def test_reports_without_a_common_object_are_refused(real):
    other = copy.deepcopy(real)
    other["objects"] = {"elsewhere": other["objects"]["eval09_T"]}
    assert "elsewhere" in paired.unmatched_objects(real, other)
    with pytest.raises(paired.ReportError, match="no object in common"):
        paired.paired_rows(real, other)


def test_a_compare_report_gives_a_one_line_error(tmp_path, capsys):
    f = tmp_path / "r.json"
    f.write_text(json.dumps({"compare": True, "methods": {}}))
    with pytest.raises(SystemExit) as exc:
        paired.main([str(f), str(f)])
    assert exc.value.code == 2
    assert "single-policy" in capsys.readouterr().err.strip().splitlines()[-1]


def test_a_missing_file_gives_a_one_line_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        paired.main([str(tmp_path / "none.json"), str(tmp_path / "none.json")])
    assert "cannot read" in capsys.readouterr().err


def test_a_plain_and_a_gzip_copy_of_a_report_load_the_same(real, tmp_path):
    plain = tmp_path / "r.json"
    plain.write_text(json.dumps(real))
    assert paired.load_report(str(plain)) == real


@pytest.mark.parametrize("damage", ["truncated", "corrupt"])
def test_a_damaged_gzip_report_gives_a_one_line_error(tmp_path, capsys, damage):
    raw = SHIPPED.read_bytes()
    bad = raw[: len(raw) // 2] if damage == "truncated" else raw[:20] + bytes(200) + raw[220:]
    f = tmp_path / "r.json.gz"
    f.write_bytes(bad)
    with pytest.raises(SystemExit) as exc:
        paired.main([str(f), str(SHIPPED)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "cannot read" in err.strip().splitlines()[-1] and "Traceback" not in err


def test_json_that_is_not_an_object_gives_a_one_line_error(tmp_path, capsys):
    f = tmp_path / "r.json"
    f.write_text("[1]")
    with pytest.raises(SystemExit):
        paired.main([str(f), str(SHIPPED)])
    err = capsys.readouterr().err
    assert "not an eval.py --json report" in err.strip().splitlines()[-1] and "Traceback" not in err


def test_a_p_value_below_a_thousandth_is_not_printed_as_zero():
    assert paired._p(paired.mcnemar_exact(139, 40)) == "<0.001"
    assert paired._p(0.0205) == "0.021"
