#!/usr/bin/env bash
# Does the shape descriptor help a family policy (issue 17)? Two runs side by side on one GPU, the
# eighth session's family recipe (30 procedural shapes, random targets, the object's yaw
# observed, Eq. 6 with a contact floor of -1 and progress shaping 100/m, 1024 envs), without and
# with --observe-object-shape 8 (pushjax.footprint). PARALLEL: steps/s are shared-GPU figures;
# env steps to >= 95 % are not affected. Evaluate both on the evaluation set afterwards (CPU):
#   python eval.py --checkpoint RUN --object-xml mjcf/objects/eval_set/*.xml --episodes 50
# Usage: IMPL="--impl warp" bash bench/family_shape.sh [SECONDS]
secs=${1:-470}
F="--preset fast --seed 0 --object-family train --family-count 30 --total-steps 20000000 --epochs 100 \
--randomize-target --observe-object-yaw --contact-floor -1 --progress-shaping 100 --num-envs 1024"
PARALLEL=1 bash "$(dirname "$0")/gpu_suite.sh" \
  "fam30:0:$secs:$F" \
  "fam30-shape8:10:$((secs - 10)):$F --observe-object-shape 8"
