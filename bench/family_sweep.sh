#!/usr/bin/env bash
# Family training on one GPU (issue 17): procedural training shapes (pushjax.shapes "train"),
# random targets, the object's yaw observed, Eq. 6 with a contact floor and progress shaping 100/m
# (the eighth session's recipe, >= 95 % on ten shapes). Two runs side by side: ten shapes (the
# shipped checkpoints/contact_family's family) and thirty (six L shapes spanning the 5-8 cm arm
# range, for the evaluation set's L's). PARALLEL: steps/s are shared-GPU figures; env steps to
# >= 95 % are not affected. Usage: IMPL="--impl warp" bash bench/family_sweep.sh [SECONDS]
secs=${1:-480}
F="--preset fast --seed 0 --object-family train --total-steps 20000000 --epochs 100 --randomize-target \
--observe-object-yaw --contact-floor -1 --progress-shaping 100 --num-envs 1024"
PARALLEL=1 bash "$(dirname "$0")/gpu_suite.sh" \
  "fam10:0:$secs:$F --family-count 10" \
  "fam30:10:$((secs - 10)):$F --family-count 30"
