#!/usr/bin/env bash
# Table I's flat-ground claims (VEL, PER) under the fair protocol: 4 agents x train-flat x
# seeds 0-4, 2 M frames, 20 eval episodes, from the same frozen commit 806441b as the
# stairs sweep (experiments/sweeps/fair_stairs.sh). Resumable.
#   experiments/sweeps/fair_flat.sh              # OUT defaults to results/sweeps/fair-flat
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
COMMIT=806441bcfd60559901fac85c10cd58bb642867e9
FROZEN=${FROZEN:-$REPO/../frozen-${COMMIT:0:7}}
OUT=${OUT:-$REPO/results/sweeps/fair-flat}
[ -d "$FROZEN" ] || git -C "$REPO" worktree add --detach "$FROZEN" "$COMMIT"
[ "$(git -C "$FROZEN" rev-parse HEAD)" = "$COMMIT" ] || { echo "$FROZEN is not at $COMMIT" >&2; exit 1; }
cd "$FROZEN"
PYTHONPATH="$FROZEN" python -m pmfsm sweep --agents "${AGENTS:-pmfsm-reflex,pmtg,pmfsm,pmtg-contact}" \
    --tasks train-flat --seeds "${SEEDS:-0-4}" --cpus-per-run 1 --episodes 20 --out "$OUT"
