"""One line per training run: final and best success, and when the run first reached a threshold.

  python -m pushjax.training.summary runs/contact-s0 runs/contact-s1 runs/contact-s2 [--threshold 0.95]

Per run: device, envs, updates per step; final success; the first evaluation at or above the
threshold (environment steps, gradient steps, wall-clock seconds since the run started,
compilation included); mean training steps/s; peak device memory. With several runs it adds
the mean and the spread (min-max) of the final success and of the time to the threshold over
the runs that reached it. Times come from ``metrics.jsonl`` (``wall_s``); gradient steps are
the learner's own count where logged (pushjax learner), else env steps / envs x updates per step
(Brax SAC). Stability: the lowest success after the first hit and how far the run went past it.
For a resumed run, ``wall_s`` (and so the wall-clock here) counts from the resume.
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
from dataclasses import dataclass

from pushjax.training.logs import read_metrics


@dataclass(frozen=True)
class RunSummary:
    name: str
    device: str
    num_envs: int
    updates_per_step: int
    final_success: float
    best_success: float
    epochs: int
    env_steps: int
    steps_to_threshold: int | None   # env steps at the first evaluation >= threshold
    grad_steps_to_threshold: int | None
    wall_to_threshold_s: float | None
    mean_sps: float
    peak_mem_gb: float | None
    # Stability (issue 14): the lowest success of the evaluations after the first hit, and how
    # far the run went on (last env steps / env steps at the hit; the target asks for >= 3).
    min_after_threshold: float | None = None
    trained_past_threshold: float | None = None


def summarize(run_dir: str | pathlib.Path, threshold: float = 0.95) -> RunSummary:
    run_dir = pathlib.Path(run_dir)
    recs = read_metrics(run_dir)
    if not recs:
        raise FileNotFoundError(f"{run_dir} has no metrics.jsonl (not a training run, or no epoch finished)")
    try:
        meta = json.loads((run_dir / "config.json").read_text())
    except (OSError, ValueError):
        meta = {}
    cfg = meta.get("config", {})
    envs = int(cfg.get("num_envs", 0))
    upd = int(cfg.get("sac", {}).get("grad_updates_per_step", 0))
    hit = next((r for r in recs if r["success_rate"] >= threshold), None)
    sps = [r["sps"] for r in recs if isinstance(r.get("sps"), (int, float)) and math.isfinite(r["sps"])]
    mem = [r["peak_device_mem_gb"] for r in recs if "peak_device_mem_gb" in r]
    grad = None
    if hit is not None and "grad_steps" in hit:  # the pushjax learner logs its own count
        grad = int(hit["grad_steps"])
    elif hit is not None and envs:
        grad = int(hit["env_steps"] // envs * upd)
    later = [r["success_rate"] for r in recs if hit is not None and r["epoch"] > hit["epoch"]]
    past = recs[-1]["env_steps"] / hit["env_steps"] if hit is not None and hit["env_steps"] else None
    return RunSummary(
        name=run_dir.name, device=str(meta.get("device_kind", "?")), num_envs=envs, updates_per_step=upd,
        final_success=recs[-1]["success_rate"], best_success=max(r["success_rate"] for r in recs),
        epochs=recs[-1]["epoch"], env_steps=recs[-1]["env_steps"],
        steps_to_threshold=None if hit is None else int(hit["env_steps"]), grad_steps_to_threshold=grad,
        wall_to_threshold_s=None if hit is None else float(hit["wall_s"]),
        mean_sps=sum(sps) / len(sps) if sps else float("nan"), peak_mem_gb=max(mem) if mem else None,
        min_after_threshold=min(later) if later else None, trained_past_threshold=past)


def _fmt(v, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def table(summaries: list[RunSummary], threshold: float) -> str:
    pct = f"{threshold:.0%}"
    lines = [f"| run | device | envs x updates | final success | best | env steps to {pct} | grad steps to {pct} "
             f"| wall to {pct} (s) | min success after | trained past it | steps/s | peak mem (GB) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        lines.append(f"| {s.name} | {s.device} | {s.num_envs} x {s.updates_per_step} | {s.final_success:.2f} "
                     f"| {s.best_success:.2f} | {_fmt(s.steps_to_threshold, ',')} | {_fmt(s.grad_steps_to_threshold, ',')} "
                     f"| {_fmt(s.wall_to_threshold_s, '.0f')} | {_fmt(s.min_after_threshold, '.2f')} "
                     f"| {_fmt(s.trained_past_threshold, '.1f')}x | {s.mean_sps:,.0f} | {_fmt(s.peak_mem_gb, '.2f')} |")
    if len(summaries) > 1:
        fin = [s.final_success for s in summaries]
        hits = [s.wall_to_threshold_s for s in summaries if s.wall_to_threshold_s is not None]
        line = (f"\n{len(summaries)} runs: final success mean {sum(fin) / len(fin):.2f} "
                f"(min {min(fin):.2f}, max {max(fin):.2f}); reached {pct}: {len(hits)}/{len(summaries)}")
        if hits:
            line += f", wall to {pct} mean {sum(hits) / len(hits):.0f} s (min {min(hits):.0f}, max {max(hits):.0f})"
        lines.append(line)
    return "\n".join(lines)


def main(argv=None) -> int:
    from pushjax.cli_args import Parser  # noqa: PLC0415
    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", help="run directories (each with metrics.jsonl)")
    p.add_argument("--threshold", type=float, default=0.95, help="success rate to time (default 0.95)")
    a = p.parse_args(argv)
    try:
        rows = [summarize(r, a.threshold) for r in a.runs]
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(table(rows, a.threshold))
    return 0


if __name__ == "__main__":
    sys.exit(main())
