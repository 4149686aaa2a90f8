"""bench/pooled_success.py: one policy's per-object success pooled over reports of other seeds.
The reports here are a shipped eval.py report (its real layout) with fields changed."""
import copy
import json

import pytest
from bench_scripts import SHIPPED_REPORT as SHIPPED
from bench_scripts import load_script

pooled = load_script("pooled_success")


@pytest.fixture(scope="module")
def real():
    return pooled.load_report(str(SHIPPED))


def _seeded(report, seed, successes=None):
    r = copy.deepcopy(report)
    r["seed"] = seed
    if successes is not None:
        for name, obj in r["objects"].items():
            obj["per_episode"] = [{**e, "success": s} for e, s in zip(obj["per_episode"], successes[name])]
    return r


def test_successes_are_summed_over_the_reports(real):
    names = list(real["objects"])
    n = len(real["objects"][names[0]]["per_episode"])
    a = _seeded(real, 0, {k: [True] * n for k in names})
    b = _seeded(real, 1, {k: [i < n // 2 for i in range(n)] for k in names})
    rows = pooled.pooled([("a", a), ("b", b)])
    assert list(rows) == names
    assert rows[names[0]] == (n + n // 2, 2 * n)


def test_reports_of_another_checkpoint_are_refused(real):
    other = _seeded(real, 1)
    other["checkpoint"] = "runs/elsewhere/final"
    with pytest.raises(pooled.ReportError, match="one policy"):
        pooled.pooled([("a", _seeded(real, 0)), ("b", other)])


def test_the_same_seed_twice_is_refused(real):
    with pytest.raises(pooled.ReportError, match="count twice"):
        pooled.pooled([("a", _seeded(real, 0)), ("b", _seeded(real, 0))])


def test_another_episode_setting_is_refused(real):
    other = _seeded(real, 1)
    other["episodes_per_object"] = 7
    with pytest.raises(pooled.ReportError, match="only the seed may differ"):
        pooled.pooled([("a", _seeded(real, 0)), ("b", other)])


def test_another_behaviour_of_the_same_checkpoint_is_refused(real):
    other = _seeded(real, 1)
    other["explore_when_stalled"] = not real.get("explore_when_stalled")
    with pytest.raises(pooled.ReportError, match="another behaviour"):
        pooled.pooled([("a", _seeded(real, 0)), ("b", other)])


def test_the_same_checkpoint_on_another_arm_or_height_is_refused(real):
    other = _seeded(real, 1)
    other["task"] = {**real["task"], "pusher_height_m": 0.008}
    with pytest.raises(pooled.ReportError, match="task pusher_height_m differ"):
        pooled.pooled([("a", _seeded(real, 0)), ("b", other)])


def test_a_setting_only_one_report_records_is_refused(real):
    other = _seeded(real, 1)
    del other["episodes_per_object"]
    with pytest.raises(pooled.ReportError, match="episodes_per_object recorded by only one"):
        pooled.pooled([("a", _seeded(real, 0)), ("b", other)])


@pytest.mark.parametrize("seed", [None, "0", True])
def test_a_report_without_an_integer_seed_is_refused(real, seed):
    other = _seeded(real, 1)
    other["seed"] = seed
    with pytest.raises(pooled.ReportError, match="records no seed"):
        pooled.pooled([("a", _seeded(real, 0)), ("b", other)])


def test_one_report_alone_is_a_one_line_error(capsys):
    with pytest.raises(SystemExit) as exc:
        pooled.main([str(SHIPPED)])
    assert exc.value.code == 2
    assert "two or more reports" in capsys.readouterr().err.strip().splitlines()[-1]


def test_other_objects_are_refused(real):
    other = _seeded(real, 1)
    other["objects"] = {"elsewhere": other["objects"]["eval09_T"]}
    with pytest.raises(pooled.ReportError, match="other objects"):
        pooled.pooled([("a", _seeded(real, 0)), ("b", other)])


def test_the_cli_prints_the_totals_and_names_the_lowest(real, tmp_path, capsys):
    for seed in (0, 1):
        (tmp_path / f"r{seed}.json").write_text(json.dumps(_seeded(real, seed)))
    assert pooled.main([str(tmp_path / "r0.json"), str(tmp_path / "r1.json")]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    rates = {k: v["success_rate"] for k, v in real["objects"].items()}
    low = min(rates, key=rates.get)
    assert out[-1].endswith(f"lowest {rates[low]:.3f} ({low})")
    total = sum(v["successes"] for v in real["objects"].values())
    assert f"({2 * total} of {2 * sum(v['episodes'] for v in real['objects'].values())} episodes)" in out[-1]


def test_a_bad_file_gives_a_one_line_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        pooled.main([str(tmp_path / "none.json"), str(SHIPPED)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "cannot read" in err.strip().splitlines()[-1] and "Traceback" not in err


def test_an_excluded_object_leaves_the_mean_and_the_lowest(real, tmp_path, capsys):
    names = list(real["objects"])
    n = len(real["objects"][names[0]]["per_episode"])
    worst = names[3]
    succ = {k: [True] * n for k in names}
    succ[worst] = [False] * n
    for seed in (0, 1):
        (tmp_path / f"r{seed}.json").write_text(json.dumps(_seeded(real, seed, succ)))
    files = [str(tmp_path / "r0.json"), str(tmp_path / "r1.json")]
    assert pooled.main(files) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1].endswith(f"lowest 0.000 ({worst})")
    assert pooled.main(files + ["--exclude", worst]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[-1] == (f"  mean 1.0000 ({2 * n * (len(names) - 1)} of {2 * n * (len(names) - 1)} episodes, "
                       f"without {worst}), lowest 1.000 ({names[0]})")
    assert any(line.split()[0] == worst and line.endswith("(left out)") for line in out)


def test_excluding_an_unknown_object_is_a_one_line_error(real, tmp_path, capsys):
    for seed in (0, 1):
        (tmp_path / f"r{seed}.json").write_text(json.dumps(_seeded(real, seed)))
    with pytest.raises(SystemExit) as exc:
        pooled.main([str(tmp_path / "r0.json"), str(tmp_path / "r1.json"), "--exclude", "vl99_nothing"])
    assert exc.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "vl99_nothing: no such object" in last


def test_excluding_every_object_is_refused_and_a_repeated_name_counts_once(real):
    rows = pooled.pooled([("a", _seeded(real, 0)), ("b", _seeded(real, 1))])
    with pytest.raises(pooled.ReportError, match="leaves no object"):
        pooled.summary(rows, tuple(rows))
    name = next(iter(rows))
    assert pooled.summary(rows, (name,)) == pooled.summary(rows, tuple(dict.fromkeys((name, name))))


def test_a_name_given_twice_is_named_once_in_the_output(real, tmp_path, capsys):
    for seed in (0, 1):
        (tmp_path / f"r{seed}.json").write_text(json.dumps(_seeded(real, seed)))
    name = next(iter(real["objects"]))
    files = [str(tmp_path / "r0.json"), str(tmp_path / "r1.json")]
    assert pooled.main(files + ["--exclude", name, "--exclude", name]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert f"episodes, without {name})" in last and f"{name}, {name}" not in last
