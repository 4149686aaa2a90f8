#!/usr/bin/env bash
# Family training variants side by side on one GPU (issue 17): ten procedural training shapes
# (pushjax.shapes "train"), fixed and random targets, with and without Eq. 6's contact floor and a
# larger progress shaping. PARALLEL: steps/s are shared-GPU figures; env steps to >= 95 % are not
# affected. Usage: IMPL="--impl warp" bash bench/family_sweep.sh [SECONDS]
secs=${1:-480}
F="--preset fast --seed 0 --object-family train --total-steps 20000000 --epochs 100"
PARALLEL=1 bash "$(dirname "$0")/gpu_suite.sh" \
  "fam-fix-floor:0:$secs:$F --contact-floor -1" \
  "fam-rnd-floor:0:$secs:$F --randomize-target --contact-floor -1" \
  "fam-rnd-floor-ps100:0:$secs:$F --randomize-target --contact-floor -1 --progress-shaping 100" \
  "fam-rnd-ps100:0:$secs:$F --randomize-target --progress-shaping 100"
