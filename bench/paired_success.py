"""Two evaluation reports of the same episodes, compared episode by episode.

``eval.py`` with the same ``--seed``, ``--episodes`` and physics options plays the same episodes
(the same object poses, targets, masses and frictions) for every policy, so two reports can be
paired: per object, how many episodes only the new policy solved, how many only the base solved,
and McNemar's exact two-sided p-value for "they succeed equally often" (``pushjax.evaluation.stats``).
Paired counts are far more sensitive than two success rates side by side (on 200 episodes,
0.91 vs 0.93 is well inside either rate's 95 % interval).

    python bench/paired_success.py docs/generalization/family_ft30_table1phys_200/report.json \\
        docs/generalization/cpu20-broad-bc10_e05_table1phys_200/report.json

Each report must come from a single-policy ``eval.py --json`` run; the objects both have are compared.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

REPO = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pushjax.evaluation.stats import mcnemar_exact  # noqa: E402

# settings that change which episodes are played; two reports pair only if these agree
PAIRING_KEYS = ("seed", "episodes_per_object", "randomize_physics", "ranges", "randomize_target", "max_steps_override")


class ReportError(Exception):
    """A report that cannot be read or paired; the message says why."""


def load_report(path: str) -> dict:
    try:
        report = json.loads(pathlib.Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ReportError(f"{path}: cannot read it as a JSON report ({exc.__class__.__name__})") from None
    if report.get("compare"):
        raise ReportError(f"{path}: a --compare report; give single-policy reports (eval.py --checkpoint ... --json)")
    if not isinstance(report.get("objects"), dict):
        raise ReportError(f"{path}: no per-object results; is it an eval.py --json report?")
    return report


def unchecked_keys(base: dict, new: dict) -> list[str]:
    """Pairing settings one of the reports does not record (reports older than the setting)."""
    return [k for k in PAIRING_KEYS if (k in base) != (k in new)]


def paired_rows(base: dict, new: dict) -> list[dict]:
    """One row per object both reports have: rates, stalls and the discordant counts. Settings
    that both reports record must agree; one that only one records cannot be checked."""
    for key in PAIRING_KEYS:
        if key in base and key in new and base[key] != new[key]:
            raise ReportError(f"the reports played different episodes: {key} is {base[key]!r} vs {new[key]!r}")
    rows = []
    for name, b in base["objects"].items():
        n = new["objects"].get(name)
        if n is None:
            continue
        sb = [e["success"] for e in b["per_episode"]]
        sn = [e["success"] for e in n["per_episode"]]
        if len(sb) != len(sn):
            raise ReportError(f"{name}: {len(sb)} vs {len(sn)} episodes")
        only_new = sum(x and not y for x, y in zip(sn, sb))
        only_base = sum(y and not x for x, y in zip(sn, sb))
        rows.append({"object": name, "base": b["success_rate"], "new": n["success_rate"],
                     "base_stalled": b["stalled"], "new_stalled": n["stalled"],
                     "only_new": only_new, "only_base": only_base, "p": mcnemar_exact(only_new, only_base)})
    if not rows:
        raise ReportError("the reports have no object in common")
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("base", help="the reference report (eval.py --json)")
    p.add_argument("new", nargs="+", help="reports to compare with it, episode by episode")
    args = p.parse_args(argv)
    try:
        base = load_report(args.base)
        for path in args.new:
            new = load_report(path)
            rows = paired_rows(base, new)
            print(f"{path} against {args.base}")
            missing = unchecked_keys(base, new)
            if missing:
                print(f"  (not recorded by both, so not checked: {', '.join(missing)})")
            print(f"  {'object':18s} {'base':>6s} {'new':>6s} {'stalls':>9s} {'new only':>9s} {'base only':>10s} {'p':>6s}")
            for r in rows:
                print(f"  {r['object']:18s} {r['base']:6.3f} {r['new']:6.3f} {r['base_stalled']:4d}/{r['new_stalled']:<4d}"
                      f" {r['only_new']:9d} {r['only_base']:10d} {r['p']:6.3f}")
            a, b = sum(r["only_new"] for r in rows), sum(r["only_base"] for r in rows)
            rates = [r["new"] for r in rows]
            print(f"  all {len(rows)} objects: new only {a}, base only {b}, p {mcnemar_exact(a, b):.3f}; "
                  f"new mean {sum(rates) / len(rates):.3f}, lowest {min(rates):.3f}")
    except ReportError as exc:
        p.error(str(exc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
