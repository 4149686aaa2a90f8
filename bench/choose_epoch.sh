#!/usr/bin/env bash
# Choose a checkpoint among a run's kept epochs (train.py --keep-epochs) on the validation set, then
# report the chosen ones on the evaluation set (issue 17): the evaluation set never chooses.
#   bash bench/choose_epoch.sh RUN [EPISODES] [EPOCH ...]      (EPOCH: a name in RUN/epochs, e.g. 005)
# Writes, in RUN/choose/: val.{txt,json} and val-anyyaw.{txt,json} (every epoch on
# mjcf/objects/val_set with Table 1's start yaws, and with every start yaw); picks.txt (the epochs
# given, else the rule's pick: the highest lowest success over both validation tables, the mean
# of both breaking ties); eval.{txt,json} and eval-anyyaw.{txt,json} (the picks on the evaluation
# set: the five built-in objects and mjcf/objects/eval_set). EPISODES: per object (default 50);
# EVAL_EPISODES=N evaluates the picks with N episodes per object instead (50 cannot separate
# 0.95 from 0.90: see eval.py's 95% interval); VAL=DIR validates on DIR/*.xml instead of
# mjcf/objects/val_set (mjcf/objects/val_large: 20 shapes, more L's and T's).
set -euo pipefail
run=${1:?usage: bash bench/choose_epoch.sh RUN [EPISODES] [EPOCH ...]}; eps=${2:-50}; shift $(( $# < 2 ? $# : 2 ))
[ -d "$run/epochs" ] || { echo "choose_epoch.sh: $run/epochs not found (train with --keep-epochs)" >&2; exit 2; }
valdir=${VAL:-$(dirname "$0")/../mjcf/objects/val_set}
[ -d "$valdir" ] || { echo "choose_epoch.sh: validation set $valdir is not a directory" >&2; exit 2; }
valdir=$(cd "$valdir" && pwd); run=$(cd "$run" && pwd); cd "$(dirname "$0")/.."   # eval.py and mjcf/ from the repository root
out=$run/choose; mkdir -p "$out"
any="--yaw-range -3.1416 3.1416"
shopt -s nullglob; valxml=("$valdir"/*.xml); shopt -u nullglob
[ ${#valxml[@]} -gt 0 ] || { echo "choose_epoch.sh: no *.xml in $valdir" >&2; exit 2; }
val=(--object-xml "${valxml[@]}" --episodes "$eps" --no-figures --quiet)
python eval.py --compare "$run"/epochs/* "${val[@]}" --json "$out/val.json" --overwrite > "$out/val.txt"
python eval.py --compare "$run"/epochs/* "${val[@]}" $any --json "$out/val-anyyaw.json" --overwrite > "$out/val-anyyaw.txt"
picks=("$@")
if [ ${#picks[@]} -eq 0 ]; then
  picks=($(python - "$out" <<'PY'
import json, sys
reports = [json.load(open(f"{sys.argv[1]}/{n}.json")) for n in ("val", "val-anyyaw")]
tables = [r.get("methods") or {r["method"]: r} for r in reports]  # one epoch: a single-method report
def rates(name):
    return [o["success_rate"] for t in tables for o in t[name]["objects"].values()]
best = max(tables[0], key=lambda n: (min(rates(n)), sum(rates(n))))
print(tables[0][best]["checkpoint"].rstrip("/").split("/")[-1])
PY
  ))
fi
echo "validation pick(s): ${picks[*]} (validation: $valdir, $eps episodes; evaluation: ${EVAL_EPISODES:-$eps} episodes)" | tee "$out/picks.txt"
ckpts=(); for e in "${picks[@]}"; do ckpts+=("$run/epochs/$e"); done
ev="--objects block triangle circle hexagon square --object-xml mjcf/objects/eval_set/*.xml --episodes ${EVAL_EPISODES:-$eps} --no-figures --quiet"
python eval.py --compare "${ckpts[@]}" $ev --json "$out/eval.json" --overwrite > "$out/eval.txt"
python eval.py --compare "${ckpts[@]}" $ev $any --json "$out/eval-anyyaw.json" --overwrite > "$out/eval-anyyaw.txt"
for f in "$out/eval.txt" "$out/eval-anyyaw.txt"; do   # one pick: eval.py prints no comparison table
  echo "== $f"; if grep -q '^Success rates' "$f"; then sed -n '/^Success rates/,/^highest/p' "$f"; else sed -n '/^object /,/^toppled/p' "$f"; fi
done
