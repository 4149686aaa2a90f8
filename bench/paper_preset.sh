#!/usr/bin/env bash
# The paper preset to the end on one GPU (issue 14): Eq. 6 unshaped, the paper's SAC values and
# UTD 1 (64 envs x 64 updates of batch 100 per vectorized step), 3M env steps = 150 epochs.
# The run lives in /tmp/runs/paper, which the device keeps between back-to-back calls while it
# stays warm: the first call starts it, later calls resume it (with its replay buffer).
# SIGINT at the time limit: the run saves nothing new, the last epoch's checkpoint stands.
# Usage: [IMPL="--impl warp"] bash bench/paper_preset.sh SECONDS
secs=${1:-300}
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT" /tmp/runs
export JAX_COMPILATION_CACHE_DIR=${JAXCACHE:-/tmp/jaxcache} JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS=1
if [ -f /tmp/runs/paper/config.json ]; then
  args="--resume /tmp/runs/paper"
else
  args="--preset paper --save-replay-buffer --out /tmp/runs/paper"
fi
echo "=== paper preset ($secs s): $args ${IMPL:---impl jax}" | tee -a $OUT/paper.log
timeout -s INT "$secs" python3 train.py $args ${IMPL:---impl jax} --quiet >> /tmp/runs/paper.log 2>&1
echo "rc=$?" | tee -a $OUT/paper.log
grep -v "^WARNING\|warp" /tmp/runs/paper.log | tail -3 | tee -a $OUT/paper.log
python3 - <<'PY' | tee -a $OUT/paper.log
import json
rs = [json.loads(l) for l in open("/tmp/runs/paper/metrics.jsonl")]
for r in rs[-6:]:
    print(f"  epoch {r['epoch']:>3} steps {r['env_steps']:>8} grad {r.get('grad_steps', 0):>8} wall {r['wall_s']:>7.1f}s "
          f"sps {r['sps']:>6.0f} success {r['success_rate']:.2f} return {r['mean_return']:.1f} final_d2 {r['final_distance_m']:.3f}")
print(f"  epochs {len(rs) - 1}, best success {max(r['success_rate'] for r in rs):.2f}")
PY
cp /tmp/runs/paper/metrics.jsonl $OUT/paper_metrics.jsonl
