#!/usr/bin/env bash
# Table I's flat-ground claims (VEL, PER) under the fair protocol: 4 agents x train-flat x
# seeds 0-4, 2 M frames, 20 eval episodes, from the same frozen commit 806441b as the
# stairs sweep (fair_stairs.sh, which this runs with TASK=train-flat). Resumable.
#   experiments/sweeps/fair_flat.sh              # OUT defaults to results/sweeps/fair-flat
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
TASK=train-flat OUT=${OUT:-$REPO/results/sweeps/fair-flat} exec "$REPO/experiments/sweeps/fair_stairs.sh"
