"""Evaluation figures (PNG, matplotlib's Agg backend: no display needed).

* ``success.png``: success rate per object (one method: bars; several: grouped bars,
  the paper's Table 2 as a chart).
* ``steps_histogram.png``: steps to success per object (paper Figs. 8 and 9; several
  methods are overlaid per object).
* ``trace_<method>.png``: one episode over time, d2 and the three action components
  ``dx, dy, dtheta`` (paper Fig. 12).
"""
from __future__ import annotations

import math
import pathlib
from typing import Mapping, Sequence

import numpy as np

from pushjax.evaluation.runner import ObjectRun, Trace, steps_to_success


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def success_bars(methods: Mapping[str, Sequence[ObjectRun]], path: pathlib.Path, radius_m: float = 0.02) -> pathlib.Path:
    """Success rate per object; one bar group per object, one bar per method."""
    plt = _plt()
    names = list(methods)
    objects = [r.object_name for r in next(iter(methods.values()))]
    x = np.arange(len(objects))
    width = 0.8 / len(names)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.3 * len(objects) + 1.0), 3.6))
    for j, m in enumerate(names):
        rates = [np.mean([e.success for e in r.episodes]) for r in methods[m]]
        bars = ax.bar(x + (j - (len(names) - 1) / 2) * width, rates, width, label=m)
        for b, v in zip(bars, rates):  # three or more bars per object: upright labels do not fit side by side
            ax.text(b.get_x() + b.get_width() / 2, v + 0.01, f"{v:.2f}", ha="center", va="bottom",
                    fontsize=7 if len(names) < 3 else 6, rotation=0 if len(names) < 3 else 90)
    n = len(next(iter(methods.values()))[0].episodes)
    ax.set_xticks(x, objects)
    ax.set_ylim(0, 1.3 if len(names) > 1 else 1.12)
    ax.set_ylabel(f"success rate ({radius_m * 100:.0f} cm)")
    ax.set_title(f"Success per object ({n} episodes each)")
    if len(names) > 1:
        ax.legend(fontsize=8, loc="upper center", ncol=min(len(names), 4), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def steps_histograms(methods: Mapping[str, Sequence[ObjectRun]], path: pathlib.Path, max_steps: int) -> pathlib.Path:
    """Histogram of steps to success, one panel per object, methods overlaid."""
    plt = _plt()
    objects = [r.object_name for r in next(iter(methods.values()))]
    cols = min(3, len(objects))
    rows = math.ceil(len(objects) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.8 * rows), squeeze=False)
    bins = np.linspace(0, max_steps, min(max_steps, 25) + 1)
    for i, obj in enumerate(objects):
        ax = axes[i // cols][i % cols]
        for m, runs in methods.items():
            steps = steps_to_success(runs[i])
            label = f"{m} ({len(steps)}/{len(runs[i].episodes)})"
            ax.hist(steps, bins=bins, alpha=0.6 if len(methods) > 1 else 0.9, label=label)
        ax.set_title(obj)
        ax.set_xlabel("steps to success")
        ax.set_ylabel("episodes")
        ax.legend(fontsize=7)
    for k in range(len(objects), rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def episode_trace(trace: Trace, path: pathlib.Path, title: str, control_dt: float,
                  radius_m: float = 0.02) -> pathlib.Path:
    """d2 and the action components of one episode over time (paper Fig. 12)."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.0, 4.8), sharex=True)
    t = np.arange(len(trace.d2)) * control_dt
    a1.plot(t, trace.d2, color="k", label="d2 (object-target)")
    a1.axhline(radius_m, color="g", ls="--", lw=0.8, label=f"success radius {radius_m * 100:.0f} cm")
    a1.set_ylabel("d2 [m]")
    a1.legend(fontsize=8)
    a1.set_title(title)
    ta = np.arange(len(trace.actions)) * control_dt
    for k, name in enumerate(("dx", "dy", "dtheta")):
        if len(trace.actions):
            a2.plot(ta, trace.actions[:, k], label=name)
    a2.set_ylim(-1.1, 1.1)
    a2.set_ylabel("action (normalized)")
    a2.set_xlabel("time [s]")
    a2.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_all(methods: Mapping[str, Sequence[ObjectRun]], out: pathlib.Path, max_steps: int,
              control_dt: float, radius_m: float = 0.02) -> list[pathlib.Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [success_bars(methods, out / "success.png", radius_m),
             steps_histograms(methods, out / "steps_histogram.png", max_steps)]
    for m, runs in methods.items():
        # The first traced episode of the first object (the training block by default).
        for r in runs:
            if r.traces:
                tr = r.traces[0]
                outcome = "success" if tr.success else "no success"
                safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in m)
                paths.append(episode_trace(tr, out / f"trace_{safe}.png",
                                           f"{m} on {r.object_name}, episode 0 ({outcome})", control_dt, radius_m))
                break
    return paths
