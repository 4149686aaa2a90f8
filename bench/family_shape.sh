#!/usr/bin/env bash
# What lets a family policy push the evaluation set's L shapes (issue 17)? Five runs side by side on
# one GPU, the eighth session's family recipe on `train-stable` (30 procedural shapes, none that
# topple; six L's from squat to long and thin, two with the CoM in a 4.5 / 5.2 cm notch), random
# targets, the object's yaw observed, Eq. 6 with a contact floor of -1 and progress shaping 100/m,
# 1024 envs:
#   fam30              the recipe;
#   fam30-shape8       + the shape descriptor (--observe-object-shape 8, pushjax.footprint);
#   fam30-demo         + scripted exploration in 25 % of the training envs (--demo-fraction 0.25:
#                      the scripted pusher alone scores 0.98-1.00 on every evaluation shape; 0.25
#                      is the CPU-measured setting of the tenth session);
#   fam30-shape8-demo  descriptor and scripted exploration;
#   fam30-demo10       scripted exploration in 10 % only.
# PARALLEL: steps/s are shared-GPU figures; env steps to >= 95 % are not affected. Evaluate them on
# the evaluation set afterwards (CPU):
#   python eval.py --compare RUN... --object-xml mjcf/objects/eval_set/*.xml --episodes 50
# Usage: IMPL="--impl warp" bash bench/family_shape.sh [SECONDS]
secs=${1:-470}
F="--preset fast --seed 0 --object-family train-stable --family-count 30 --total-steps 20000000 --epochs 100 \
--randomize-target --observe-object-yaw --contact-floor -1 --progress-shaping 100 --num-envs 1024"
PARALLEL=1 bash "$(dirname "$0")/gpu_suite.sh" \
  "fam30:0:$secs:$F" \
  "fam30-shape8:5:$((secs - 5)):$F --observe-object-shape 8" \
  "fam30-demo:10:$((secs - 10)):$F --demo-fraction 0.25" \
  "fam30-shape8-demo:15:$((secs - 15)):$F --observe-object-shape 8 --demo-fraction 0.25" \
  "fam30-demo10:20:$((secs - 20)):$F --demo-fraction 0.1"
