"""Per-epoch training logs: terminal progress, ``metrics.jsonl`` and TensorBoard."""
from __future__ import annotations

import json
import math
import pathlib
import sys
import time


def epoch_record(step: int, metrics: dict, wall_s: float, epoch: int) -> dict:
    """The figures logged each epoch, from Brax's evaluation metrics."""
    g = lambda k, d=float("nan"): float(metrics.get(k, d))  # noqa: E731
    rec = {
        "epoch": epoch,
        "env_steps": int(step),
        "wall_s": round(wall_s, 2),
        "success_rate": g("eval/episode_success"),
        "mean_return": g("eval/episode_reward"),
        "mean_episode_length": g("eval/avg_episode_length"),
        "final_distance_m": g("eval/episode_final_d2"),
        "failure_rate": g("eval/episode_failure"),
        "nonfinite": g("eval/episode_nonfinite"),
        "sps": g("training/sps"),
        "alpha": g("training/alpha"),
        "critic_loss": g("training/critic_loss"),
        "actor_loss": g("training/actor_loss"),
    }
    for k, v in metrics.items():
        if k.startswith("eval/episode_reward/") or k in ("eval/episode_theta", "eval/episode_d3", "eval/episode_contact"):
            rec[k.replace("eval/episode_", "")] = float(v)
    return rec


class RunLogger:
    def __init__(self, run_dir: pathlib.Path, total_steps: int, epochs: int, start_step: int = 0,
                 quiet: bool = False, t0: float | None = None):
        self.run_dir = run_dir
        self.total_steps = total_steps
        self.epochs = epochs
        self.start_step = start_step
        self.quiet = quiet
        self.t0 = time.time() if t0 is None else t0  # wall_s origin (seconds since the epoch)
        self.path = run_dir / "metrics.jsonl"
        self._tb = None
        try:
            from tensorboardX import SummaryWriter  # noqa: PLC0415
            self._tb = SummaryWriter(str(run_dir / "tensorboard"))
        except Exception:  # tensorboardX is optional
            self._tb = None

    def elapsed(self) -> float:
        return time.time() - self.t0

    def log(self, rec: dict) -> None:
        with self.path.open("a") as f:
            f.write(json.dumps(rec) + "\n")
        if self._tb is not None:
            for k, v in rec.items():
                if isinstance(v, (int, float)) and k not in ("epoch", "env_steps") and math.isfinite(v):
                    self._tb.add_scalar(k, v, rec["env_steps"])
            self._tb.flush()
        if not self.quiet:
            self._print(rec)

    def _print(self, rec: dict) -> None:
        done = max(rec["env_steps"] - self.start_step, 0)
        left = max(self.total_steps - rec["env_steps"], 0)
        rate = done / max(self.elapsed(), 1e-9)
        eta = left / rate if rate > 0 and done > 0 else float("nan")
        frac = min(rec["env_steps"] / max(self.total_steps, 1), 1.0)
        bar = "#" * int(frac * 20)
        eta_s = f"{eta / 60:5.1f} min" if math.isfinite(eta) else "   ?   "
        print(f"[{bar:<20}] epoch {rec['epoch']:>3}/{self.epochs}  steps {rec['env_steps']:>9,}  "
              f"{rec['sps']:>8,.0f} steps/s  ETA {eta_s}  success {rec['success_rate']:.2f}  "
              f"return {rec['mean_return']:8.1f}  final d2 {rec['final_distance_m'] * 100:5.1f} cm  "
              f"alpha {rec['alpha']:.3f}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._tb is not None:
            self._tb.close()


def read_metrics(run_dir: str | pathlib.Path) -> list[dict]:
    path = pathlib.Path(run_dir) / "metrics.jsonl"
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


class StartupClock:
    """Where the seconds before the first evaluation go (``startup_s`` of the first metrics row):
    ``setup`` from ``started_at`` (process start: imports, JAX and device initialization, and with
    ``--resume`` reading the checkpoint) to the clock's creation, then one entry per ``lap``.
    The pushjax learner laps ``environment`` (scene, MJX model, learner and replay-buffer
    initialization), ``compile`` (tracing or loading, lowering and compiling the programs, and
    the first reset) and ``first_evaluation`` (the step-0 evaluation); ``--algo brax`` laps
    ``environment`` and ``compile_and_first_evaluation`` (Brax does both inside ``sac.train``)."""

    def __init__(self, started_at: float | None):
        self.last = time.time()
        self.phases = {"setup": self.last - started_at if started_at is not None else 0.0}

    def lap(self, name: str) -> None:
        now = time.time()
        self.phases[name] = now - self.last
        self.last = now

    def summary(self) -> dict:
        return {k: round(v, 2) for k, v in self.phases.items()}

    def line(self) -> str:
        return "startup: " + ", ".join(f"{k.replace('_', ' ')} {v:.1f} s" for k, v in self.phases.items())
