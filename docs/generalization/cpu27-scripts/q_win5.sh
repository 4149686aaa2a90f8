. .venv/bin/activate
ev() { d=runs/s27/$1; shift; mkdir -p $d; taskset -c $core python eval.py "$@" --no-figures --quiet --json $d/report.json.gz --overwrite > $d/report.txt 2> $d.log; }
core=$1; S=checkpoints/contact_family_sync
if [ $core = 0 ]; then
ev win5_explore_eval --checkpoint $S --object-xml mjcf/objects/eval_set/*.xml --randomize-physics --episodes 200 --explore-when-stalled --explore-progress-steps 5
ev win5_explore_anystart --checkpoint $S --object-xml mjcf/objects/eval_set/*.xml --randomize-physics --episodes 100 --pusher-start-anywhere 1 --explore-when-stalled --explore-progress-steps 5
else
ev win5_explore_builtin --checkpoint $S --episodes 200 --explore-when-stalled --explore-progress-steps 5
ev win5_explore_widephys --checkpoint $S --objects block triangle circle hexagon square --object-xml mjcf/objects/eval_set/*.xml --episodes 200 --mass-range 0.1 0.8 --friction-range 0.3 1.2 --explore-when-stalled --explore-progress-steps 5
fi
echo done > runs/s27/q_win5_$core.done
