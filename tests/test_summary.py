"""The run summary finds the first evaluation at or above the threshold."""
import json

from pushjax.training import summary


def _run(tmp_path, name, successes, envs=256, upd=32):
    d = tmp_path / name
    d.mkdir()
    (d / "config.json").write_text(json.dumps({"config": {"num_envs": envs, "sac": {"grad_updates_per_step": upd}},
                                               "device_kind": "test"}))
    with (d / "metrics.jsonl").open("w") as f:
        for i, s in enumerate(successes):
            f.write(json.dumps({"epoch": i, "env_steps": i * 2560, "wall_s": 10.0 * i, "success_rate": s, "mean_return": -s,
                                "sps": float("nan") if i == 0 else 100.0}) + "\n")
    return d


def test_time_to_threshold_is_the_first_hit(tmp_path):
    s = summary.summarize(_run(tmp_path, "a", [0.0, 0.5, 0.96, 0.9, 1.0]))
    assert s.steps_to_threshold == 5120 and s.wall_to_threshold_s == 20.0
    assert s.grad_steps_to_threshold == 5120 // 256 * 32
    assert s.final_success == 1.0 and s.mean_sps == 100.0
    assert s.min_after_threshold == 0.9 and s.trained_past_threshold == 2.0  # 10240 / 5120


def test_a_run_that_never_reaches_it_reports_none(tmp_path):
    s = summary.summarize(_run(tmp_path, "b", [0.0, 0.9]))
    assert s.steps_to_threshold is None
    assert "reached 95%: 1/2" in summary.table([s, summary.summarize(_run(tmp_path, "c", [1.0]))], 0.95)


def test_missing_run_is_a_one_line_error(tmp_path, capsys):
    assert summary.main([str(tmp_path / "none")]) == 2
    assert capsys.readouterr().err.startswith("error:")


def test_curves_plot_against_steps_and_wall_clock(tmp_path):
    from pushjax.training import plots

    d = _run(tmp_path, "p", [0.0, 0.5, 1.0])
    for x in ("steps", "wall"):
        out = plots.plot_runs([d], tmp_path / f"{x}.png", x_axis=x)
        assert out.stat().st_size > 1000
