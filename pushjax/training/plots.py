"""Learning curves: success rate and return versus environment steps, several runs on one figure.

  python -m pushjax.training.plots runs/contact-s0 runs/baseline-s0 --out docs/curves.png
"""
from __future__ import annotations

import argparse
import pathlib
import sys

from pushjax.training.logs import read_metrics


def plot_runs(run_dirs, out_png, labels=None, title=None, x_axis: str = "steps") -> pathlib.Path:
    """x_axis: 'steps' (environment steps) or 'wall' (minutes since the run started, compile included)."""
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, (ax_s, ax_r) = plt.subplots(1, 2, figsize=(11, 4))
    for i, rd in enumerate(run_dirs):
        recs = read_metrics(rd)
        if not recs:
            raise FileNotFoundError(f"{rd} has no metrics.jsonl")
        label = labels[i] if labels else pathlib.Path(rd).name
        x = [r["env_steps"] if x_axis == "steps" else r["wall_s"] / 60 for r in recs]
        ax_s.plot(x, [r["success_rate"] for r in recs], marker="o", ms=3, label=label)
        ax_r.plot(x, [r["mean_return"] for r in recs], marker="o", ms=3, label=label)
    xlabel = "environment steps" if x_axis == "steps" else "wall-clock (min, compile included)"
    ax_s.set(xlabel=xlabel, ylabel="success rate (2 cm)", ylim=(-0.02, 1.02), title="success")
    ax_r.set(xlabel=xlabel, ylabel="mean episode return", title="return")
    for ax in (ax_s, ax_r):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    out = pathlib.Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    from pushjax.cli_args import Parser  # noqa: PLC0415
    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", help="run directories (each with metrics.jsonl)")
    p.add_argument("--labels", nargs="+", help="one label per run")
    p.add_argument("--title")
    p.add_argument("--out", default="curves.png")
    p.add_argument("--x", choices=("steps", "wall"), default="steps",
                   help="x axis: environment steps (default) or wall-clock minutes")
    a = p.parse_args(argv)
    try:
        print(plot_runs(a.runs, a.out, a.labels, a.title, a.x))
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
