# usage: bash runs/s27/q_win1.sh CORE WINDOW SEED: contact_family_sync on val_large at one window and seed
. .venv/bin/activate
core=$1; w=$2; s=$3; d=runs/s27/win${w}_val$s; mkdir -p $d
taskset -c $core python eval.py --checkpoint checkpoints/contact_family_sync --object-xml mjcf/objects/val_large/*.xml --randomize-physics --episodes 100 --explore-when-stalled --explore-progress-steps $w --seed $s --no-figures --quiet --json $d/report.json.gz --overwrite > $d/report.txt 2> $d.log
echo done > runs/s27/win${w}_val$s.done
