#!/usr/bin/env bash
# The default recipe (--preset fast) for seeds 0..N-1, one after another on one GPU (issue 14:
# 5 of 5 seeds, no collapse; issue 15: the same on --impl jax and --impl warp). Seed 0 starts with
# an empty XLA cache (a fresh machine, for Warp also an empty kernel cache when the machine is
# new); later seeds find the cache warm: their time to >= 95 % is the warm figure.
# Usage: IMPL="--impl warp" bash bench/seeds.sh [SEEDS] [SECONDS_EACH] [extra train.py args]
seeds=${1:-5}; secs=${2:-150}; shift $(( $# < 2 ? $# : 2 )); extra="$*"
export IMPL=${IMPL:---impl jax}   # MJX-JAX unless told (gpu_suite.sh alone defaults to auto)
tag=$(echo "$IMPL" | awk '{print $2}')
export JAXCACHE=/tmp/jaxcache-$tag
specs=()
for s in $(seq 0 $((seeds - 1))); do specs+=("$tag-s$s:0:$secs:--preset fast --seed $s $extra"); done
bash "$(dirname "$0")/gpu_suite.sh" "${specs[@]}"
