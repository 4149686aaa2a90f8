#!/usr/bin/env bash
# Training runs on the GPU device, packed into one tarball under $OUT (the device tool returns at
# most 8 files). Usage: [PARALLEL=1] bash bench/gpu_suite.sh NAME:DELAY:SECONDS:"train.py args" [...]
# Each run: sleep DELAY; timeout SECONDS python3 train.py ARGS --out /tmp/runs/NAME --impl auto
# (IMPL="--impl jax" to force MJX-JAX; auto picks Warp where warp-lang is installed). Until the
# sixteenth session (2026-12-17) the default was --impl jax: BENCHMARKS.md commands of this script
# without IMPL ran MJX-JAX.
# PARALLEL=1 starts the runs side by side on the one GPU (after their DELAY): their compiles
# overlap the others' training, but their steps/s are not solo figures. Runs share a persistent
# XLA compilation cache, so a run whose configuration differs only in --seed skips compiling
# once the first has compiled (start it with a DELAY).
# The tarball keeps RUN/last/learner_state.msgpack (~1 MB: critics and optimizers, for a later
# --init-from that keeps them); replay buffers and tensorboard stay behind.
set -u
mkdir -p /tmp/runs
export JAX_COMPILATION_CACHE_DIR=${JAXCACHE:-/tmp/jaxcache} JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS=1
OUT=${OUT:-/tmp/out}; mkdir -p "$OUT"
summary() {
  name=$1
  grep -v "^WARNING\|warp" /tmp/runs/$name.log | tail -4 | tee -a $OUT/suite.log
  grep "^startup:\|^compiled in" /tmp/runs/$name.log | tee -a $OUT/suite.log
  python3 - "$name" <<'PY' | tee -a $OUT/suite.log
import json, sys
try:
    lines = open(f"/tmp/runs/{sys.argv[1]}/metrics.jsonl").read().splitlines()
except OSError:
    lines = []
for line in lines:
    r = json.loads(line)
    print(f"  epoch {r['epoch']:>3} steps {r['env_steps']:>9} wall {r['wall_s']:>7.1f}s sps {r['sps']:>9.0f} success {r['success_rate']:.2f} return {r['mean_return']:.1f} final_d2 {r['final_distance_m']:.3f}")
rs = [json.loads(line) for line in lines]
hit = next((i for i, r in enumerate(rs) if r["success_rate"] >= 0.95), None)
if hit is not None:
    after = [r["success_rate"] for r in rs[hit:]]
    print(f"  >=0.95 first at {rs[hit]['wall_s']:.1f}s / {rs[hit]['env_steps']} steps; min after {min(after):.2f} over {len(after)} evals")
else:
    print("  never >= 0.95")
PY
}
( while true; do nvidia-smi --query-gpu=utilization.gpu,memory.used --format=csv,noheader >> $OUT/smi.log 2>/dev/null; sleep 10; done ) &
smi=$!
names=()
for spec in "$@"; do
  name=${spec%%:*}; rest=${spec#*:}; delay=${rest%%:*}; rest=${rest#*:}; secs=${rest%%:*}; args=${rest#*:}
  names+=("$name")
  echo "=== $name (after $delay s, $secs s): $args" | tee -a $OUT/suite.log
  if [ "${PARALLEL:-0}" = 1 ]; then
    ( sleep "$delay"; timeout "$secs" python3 train.py $args ${IMPL:---impl auto} --quiet \
      --out /tmp/runs/$name > /tmp/runs/$name.log 2>&1 ) &
  else
    sleep "$delay"; start=$(date +%s)
    timeout "$secs" python3 train.py $args ${IMPL:---impl auto} --quiet --out /tmp/runs/$name > /tmp/runs/$name.log 2>&1
    echo "rc=$? wall=$(( $(date +%s) - start ))s" | tee -a $OUT/suite.log
    summary "$name"
  fi
done
if [ "${PARALLEL:-0}" = 1 ]; then
  wait $(jobs -p | grep -v "^$smi\$")
  for name in "${names[@]}"; do echo "=== $name" | tee -a $OUT/suite.log; summary "$name"; done
fi
kill $smi 2>/dev/null
nvidia-smi --query-gpu=name,memory.used,memory.total --format=csv | tee -a $OUT/suite.log
cd /tmp/runs && tar czf $OUT/runs.tar.gz --exclude='replay.msgpack' --exclude='tensorboard' . && ls -la $OUT
