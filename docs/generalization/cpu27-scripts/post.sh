# usage: bash runs/s27/post.sh CORE RUN ; waits for RUN/last, then evaluates its epochs/002 on its own arm (synchronized, 8 mm)
core=$1; run=$2
. .venv/bin/activate
n=$(basename $run)
while [ ! -e $run/epochs/002 ] || pgrep -f "out $run( |$)" > /dev/null; do sleep 20; done
ev() { d=runs/s27/$1; shift; mkdir -p $d; taskset -c $core python eval.py "$@" --no-figures --quiet --json $d/report.json.gz --overwrite > $d/report.txt 2> $d.log; }
ES="--object-xml mjcf/objects/eval_set/*.xml --randomize-physics --episodes 200"
VL="--object-xml mjcf/objects/val_large/*.xml --randomize-physics --episodes 100 --explore-when-stalled"
C="--checkpoint $run/epochs/002"
ev ${n}_val0 $C $VL --seed 0
ev ${n}_val1 $C $VL --seed 1
ev ${n}_explore_eval $C $ES --explore-when-stalled
ev ${n}_eval $C $ES
ev ${n}_anystart $C --object-xml mjcf/objects/eval_set/*.xml --randomize-physics --episodes 100 --pusher-start-anywhere 1
echo done > runs/s27/post_${n}.done
