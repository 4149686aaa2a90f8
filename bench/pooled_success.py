"""One policy's success per object, pooled over evaluation reports that differ only in ``--seed``.

A selection rule that needs more episodes than one report holds (NOTES.md: "200 episodes per shape,
``--seed 0`` and ``--seed 1``") pools the per-episode successes of several ``eval.py --json``
reports of the same checkpoint: per object, successes / episodes over all of them, then the mean
over objects and the lowest object.

    python bench/pooled_success.py \\
        docs/generalization/cpu24-m5-s1_e04_explore_val_large_100/report.json.gz \\
        docs/generalization/cpu24-m5-s1_e04_explore_val_large_100_seed1/report.json.gz

The reports must name the same checkpoint, hold the same objects, agree on ``--explore-when-stalled``
and on every setting that defines the episodes (``bench/paired_success.py``'s pairing settings,
recorded by all of them) but the seed, and their seeds must differ (the same seed replays the
same episodes, which would count them twice).
Reports may be plain ``.json`` or gzip-compressed ``.json.gz``. A report does not record its object
files, only their names: reports on two sets with the same names (``mjcf/objects/eval_set`` and
``eval_set_inertia``) cannot be told apart here; keep them in separate folders.

``--exclude NAME`` (repeatable) leaves an object out of the mean and the lowest (its row is still
printed, marked): for a rule declared on a subset, e.g. val_large without vl12_irregular, whose
centre of mass lies outside its hull so that it falls over before any push.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
from fractions import Fraction

BENCH = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH))

from paired_success import ReportError, _episodes, _settings, load_report  # noqa: E402


def pooled(reports: list[tuple[str, dict]]) -> dict[str, tuple[int, int]]:
    """(successes, episodes) per object over ``reports`` ((path, report) pairs), in the first
    report's object order. ReportError if they are not the same policy on different seeds of the
    same episodes."""
    (first_path, first), *rest = reports
    for path, rep in reports:
        if not isinstance(rep.get("seed"), int) or isinstance(rep.get("seed"), bool):
            raise ReportError(f"{path}: records no seed; cannot tell its episodes from the others'")
    settings = lambda rep: {k: v for k, v in _settings(rep).items() if k != "seed"}  # noqa: E731
    base, seeds = settings(first), {first["seed"]: first_path}
    for path, rep in rest:
        if rep.get("checkpoint") != first.get("checkpoint"):
            raise ReportError(f"{path}: checkpoint {rep.get('checkpoint')!r}, but {first_path} has "
                              f"{first.get('checkpoint')!r}; pool reports of one policy")
        if rep.get("explore_when_stalled") != first.get("explore_when_stalled"):
            raise ReportError(f"{path}: explore_when_stalled is {rep.get('explore_when_stalled')!r}, but "
                              f"{first_path} has {first.get('explore_when_stalled')!r}: another behaviour")
        if rep.get("task") != first.get("task"):  # e.g. --servo-profile / --pusher-height, which pairing allows
            changed = sorted(k for k in {*rep.get("task", {}), *first.get("task", {})}
                             if rep.get("task", {}).get(k) != first.get("task", {}).get(k))
            raise ReportError(f"{path}: task {', '.join(changed)} differ from {first_path}'s: another behaviour")
        other = settings(rep)
        if other.keys() != base.keys():
            raise ReportError(f"{path}: {', '.join(sorted(other.keys() ^ base.keys()))} recorded by only one of "
                              f"it and {first_path}, so the episodes cannot be checked to agree")
        for key, value in base.items():
            if other[key] != value:
                raise ReportError(f"{path}: {key} is {other[key]!r}, but {first_path} has {value!r}; "
                                  "only the seed may differ")
        if rep["seed"] in seeds:
            raise ReportError(f"{path}: seed {rep['seed']} again (as {seeds[rep['seed']]}): "
                              "its episodes would count twice")
        seeds[rep["seed"]] = path
        if set(rep["objects"]) != set(first["objects"]):
            diff = sorted(set(rep["objects"]) ^ set(first["objects"]))
            raise ReportError(f"{path}: other objects than {first_path} ({', '.join(diff)})")
    out = {}
    for name in first["objects"]:
        eps = [s for _, rep in reports for s in _episodes(name, rep["objects"][name])]
        out[name] = (sum(eps), len(eps))
    return out


def summary(rows: dict[str, tuple[int, int]], exclude=()) -> tuple[Fraction, str, int, int]:
    """(mean rate, lowest object, successes, episodes) over ``rows`` but the objects in
    ``exclude``; exact fractions, so equal counts compare alike. ReportError for a name in
    ``exclude`` that ``rows`` lacks, or one that leaves nothing."""
    unknown = sorted(set(exclude) - set(rows))
    if unknown:
        raise ReportError(f"--exclude {', '.join(unknown)}: no such object in the reports "
                          f"(they hold {', '.join(rows)})")
    kept = {name: sc for name, sc in rows.items() if name not in exclude}
    if not kept:
        raise ReportError("--exclude leaves no object to summarize")
    rates = {name: Fraction(s, n) for name, (s, n) in kept.items()}
    low = min(rates, key=rates.get)
    return (sum(rates.values()) / len(rates), low, sum(s for s, _ in kept.values()),
            sum(n for _, n in kept.values()))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("reports", nargs="+", help="eval.py --json reports of one checkpoint, one per --seed (two or more)")
    p.add_argument("--exclude", action="append", default=None, metavar="NAME",
                   help="leave this object out of the mean and the lowest (repeatable)")
    args = p.parse_args(argv)
    exclude = tuple(dict.fromkeys(args.exclude or ()))  # a name given twice is left out once
    if len(args.reports) < 2:
        p.error("give two or more reports to pool (one report's rates are in eval.py's own output)")
    try:
        reports = [(path, load_report(path)) for path in args.reports]
        rows = pooled(reports)
        mean, low, total_s, total_n = summary(rows, exclude)
    except ReportError as exc:
        p.error(str(exc))
    first = reports[0][1]
    print(f"{first.get('checkpoint')}: {len(reports)} reports, seeds "
          f"{', '.join(str(r.get('seed')) for _, r in reports)}")
    print(f"  {'object':18s} {'successes':>10s} {'rate':>6s}")
    for name, (s, n) in rows.items():
        print(f"  {name:18s} {f'{s}/{n}':>10s} {s / n:6.3f}" + ("  (left out)" if name in exclude else ""))
    left_out = f", without {', '.join(exclude)}" if exclude else ""
    print(f"  mean {float(mean):.4f} ({total_s} of {total_n} episodes{left_out}), "
          f"lowest {float(Fraction(*rows[low])):.3f} ({low})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
