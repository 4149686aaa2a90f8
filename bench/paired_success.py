"""Two evaluation reports of the same episodes, compared episode by episode.

``eval.py`` draws each episode's object pose, mass and friction from ``--seed`` and the physics
options, and its target and pusher start from the policy's own task settings; two reports with
the same draws can be paired: per object, how many episodes only the new policy solved, how many
only the base solved, and McNemar's exact two-sided p-value for "they succeed equally often"
(``pushjax.evaluation.stats``). Paired counts are far more sensitive than two success rates side by
side (on 200 episodes, 0.91 vs 0.93 is well inside either rate's 95 % interval).

    python bench/paired_success.py docs/generalization/family_ft30_table1phys_200/report.json.gz \\
        docs/generalization/cpu20-broad-bc10_e05_table1phys_200/report.json.gz

Each report must come from a single-policy ``eval.py --json`` run (``.json`` or gzip-compressed
``.json.gz``, as the reports under docs/generalization are). The reports must agree on every
setting that defines the episodes (``PAIRING_KEYS`` and every task field, the step limit used among them, but
the reward's and the observation's, ``UNPAIRED_TASK_FIELDS``); a setting only one report records,
or neither (reports older than the setting), is named as unchecked. Objects are matched by name
(a report does not record the object file's path); objects in one report only are named and skipped.
The per-object p-values are not corrected for testing several objects at once (multiply by the
number of objects for Bonferroni).
"""
from __future__ import annotations

import argparse
import pathlib
import sys

REPO = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pushjax.atomic import read_json  # noqa: E402
from pushjax.evaluation.stats import mcnemar_exact  # noqa: E402

# report settings that change which episodes are played; two reports pair only if these agree
PAIRING_KEYS = ("seed", "episodes_per_object", "ranges", "randomize_physics", "backend", "physics",
                "fixed_physics_objects")
# task fields a compared policy may differ in: what it is paid and what it observes, not its episodes
UNPAIRED_TASK_FIELDS = frozenset({
    "reward", "contact_lambda", "failure_penalty", "success_bonus", "progress_shaping_per_m",
    "reach_shaping_per_m", "shaping_discount", "contact_reward_floor", "contact_force_threshold_n",
    "observe_object_yaw", "observe_object_shape",
    # the arm it runs on (eval.py --servo-profile, --pusher-height): the same draws (object, physics,
    # target, pusher start xy), the pusher at another height or moved by another generator
    "servo_profile", "pusher_height_m"})


class ReportError(Exception):
    """A report that cannot be read or paired; the message says why."""


def load_report(path: str) -> dict:
    try:
        report = read_json(path)
    except (OSError, EOFError, ValueError) as exc:
        raise ReportError(f"{path}: cannot read it as a JSON report ({exc.__class__.__name__}: {exc})") from None
    if not isinstance(report, dict):
        raise ReportError(f"{path}: holds a JSON {type(report).__name__}, not an eval.py --json report")
    if report.get("compare"):
        raise ReportError(f"{path}: a --compare report; give single-policy reports (eval.py --checkpoint ... --json)")
    if not isinstance(report.get("objects"), dict) or not isinstance(report.get("task"), dict):
        raise ReportError(f"{path}: no per-object results or task; is it an eval.py --json report?")
    return report


def _settings(report: dict) -> dict:
    """Every episode-defining setting the report records, by name (task fields as task.NAME;
    ``task.max_steps`` is the limit the episodes ran under, ``--max-steps`` included)."""
    out = {k: report[k] for k in PAIRING_KEYS if k in report}
    out |= {f"task.{k}": v for k, v in report["task"].items() if k not in UNPAIRED_TASK_FIELDS}
    return out


def unchecked_keys(base: dict, new: dict) -> list[str]:
    """Pairing settings not recorded by both reports (reports older than the setting)."""
    a, b = _settings(base), _settings(new)
    names = list(PAIRING_KEYS) + sorted({*a, *b} - set(PAIRING_KEYS))
    return [k for k in names if k not in a or k not in b]


def _episodes(name: str, obj: dict) -> list[bool]:
    try:
        return [bool(e["success"]) for e in obj["per_episode"]]
    except (KeyError, TypeError):
        raise ReportError(f"{name}: no per-episode successes in the report (eval.py --json writes them)") from None


def paired_rows(base: dict, new: dict) -> list[dict]:
    """One row per object both reports have: rates, stalls (None where a report predates the
    count) and the discordant counts. Settings both reports record must agree."""
    a, b = _settings(base), _settings(new)
    for key in a.keys() & b.keys():
        if a[key] != b[key]:
            raise ReportError(f"the reports played different episodes: {key} is {a[key]!r} vs {b[key]!r}")
    rows = []
    for name, bo in base["objects"].items():
        no = new["objects"].get(name)
        if no is None:
            continue
        sb, sn = _episodes(name, bo), _episodes(name, no)
        if len(sb) != len(sn):
            raise ReportError(f"{name}: {len(sb)} vs {len(sn)} episodes")
        only_new = sum(x and not y for x, y in zip(sn, sb))
        only_base = sum(y and not x for x, y in zip(sn, sb))
        rows.append({"object": name, "base": sum(sb) / len(sb), "new": sum(sn) / len(sn),
                     "base_stalled": bo.get("stalled"), "new_stalled": no.get("stalled"),
                     "only_new": only_new, "only_base": only_base, "p": mcnemar_exact(only_new, only_base)})
    if not rows:
        raise ReportError("the reports have no object in common")
    return rows


def unmatched_objects(base: dict, new: dict) -> list[str]:
    """Objects only one of the reports has (skipped)."""
    return sorted(set(base["objects"]) ^ set(new["objects"]))


def _count(v) -> str:
    return "-" if v is None else str(v)


def _p(v: float) -> str:
    """A p-value to three decimals; below 0.001 as ``<0.001`` (not a misleading 0.000)."""
    return "<0.001" if v < 0.001 else f"{v:.3f}"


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
            skipped = unmatched_objects(base, new)
            if skipped:
                print(f"  (in one report only, skipped: {', '.join(skipped)})")
            print(f"  {'object':18s} {'base':>6s} {'new':>6s} {'stalls':>9s} {'new only':>9s} {'base only':>10s} {'p':>6s}")
            for r in rows:
                stalls = f"{_count(r['base_stalled'])}/{_count(r['new_stalled'])}"
                print(f"  {r['object']:18s} {r['base']:6.3f} {r['new']:6.3f} {stalls:>9s}"
                      f" {r['only_new']:9d} {r['only_base']:10d} {_p(r['p']):>6s}")
            a, b = sum(r["only_new"] for r in rows), sum(r["only_base"] for r in rows)
            nr, br = [r["new"] for r in rows], [r["base"] for r in rows]
            print(f"  all {len(rows)} objects: new only {a}, base only {b}, p {_p(mcnemar_exact(a, b))}; "
                  f"mean / lowest: base {sum(br) / len(br):.3f} / {min(br):.3f}, new {sum(nr) / len(nr):.3f} / {min(nr):.3f}")
    except ReportError as exc:
        p.error(str(exc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
