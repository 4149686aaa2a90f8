#!/usr/bin/env bash
# Training runs on the GPU device, packed into one tarball under $OUT (the device tool returns at
# most 8 files). Usage: bash bench/gpu_suite.sh NAME:SECONDS:"train.py args" [...]
# Each run: timeout SECONDS python3 train.py ARGS --out /tmp/runs/NAME --impl jax
set -u
mkdir -p /tmp/runs
for spec in "$@"; do
  name=${spec%%:*}; rest=${spec#*:}; secs=${rest%%:*}; args=${rest#*:}
  echo "=== $name ($secs s): $args" | tee -a $OUT/suite.log
  start=$(date +%s)
  timeout "$secs" python3 train.py $args --impl jax --quiet --out /tmp/runs/$name > /tmp/runs/$name.log 2>&1
  echo "rc=$? wall=$(( $(date +%s) - start ))s" | tee -a $OUT/suite.log
  grep -v "^WARNING\|warp" /tmp/runs/$name.log | tail -3 | tee -a $OUT/suite.log
  python3 - "$name" <<'PY' | tee -a $OUT/suite.log
import json, sys
for line in open(f"/tmp/runs/{sys.argv[1]}/metrics.jsonl"):
    r = json.loads(line)
    print(f"  epoch {r['epoch']:>3} steps {r['env_steps']:>9} wall {r['wall_s']:>7.1f}s sps {r['sps']:>9.0f} success {r['success_rate']:.2f} return {r['mean_return']:.1f} final_d2 {r['final_distance_m']:.3f}")
PY
done
nvidia-smi --query-gpu=name,memory.used,memory.total --format=csv | tee -a $OUT/suite.log
cd /tmp/runs && tar czf $OUT/runs.tar.gz --exclude='learner_state.pkl' --exclude='tensorboard' . && ls -la $OUT
