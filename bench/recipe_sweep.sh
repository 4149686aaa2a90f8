#!/usr/bin/env bash
# Learner recipes side by side on one GPU (issue 14): pushjax's learner at 256-4096 envs and
# Brax's sac.train at the fast preset, started together (PARALLEL=1: compiles overlap; steps/s
# are shared-GPU figures, env steps to >= 95 % are not affected). Results: $OUT/suite.log and
# $OUT/runs.tar.gz (metrics.jsonl per run). Usage: bash bench/recipe_sweep.sh [SECONDS]
secs=${1:-270}
E=--seed\ 0
PARALLEL=1 bash "$(dirname "$0")/gpu_suite.sh" \
  "pj-256:0:$secs:--preset fast $E --total-steps 6000000 --epochs 150" \
  "pj-1024:0:$secs:--preset fast $E --num-envs 1024 --grad-updates-per-step 16 --batch-size 1024 --total-steps 20000000 --epochs 100" \
  "pj-1024u32:0:$secs:--preset fast $E --num-envs 1024 --grad-updates-per-step 32 --batch-size 512 --total-steps 20000000 --epochs 100" \
  "pj-2048:0:$secs:--preset fast $E --num-envs 2048 --grad-updates-per-step 8 --batch-size 4096 --total-steps 40000000 --epochs 100" \
  "pj-4096:0:$secs:--preset fast $E --num-envs 4096 --grad-updates-per-step 8 --batch-size 8192 --total-steps 40000000 --epochs 50" \
  "brax-256:0:$secs:--preset fast $E --algo brax --total-steps 6000000 --epochs 150"
