#!/usr/bin/env bash
# Table I under the fair protocol (issue 18, docs/training.md "One rule for all agents"),
# the STR claims first: 4 agents x train-stairs x seeds 0-4, 2 M frames, 20 eval episodes,
# run from a frozen worktree of commit 806441b so later changes on main never mix in.
# Resumable: finished runs are skipped, interrupted ones resume from their latest.pt.
#   experiments/sweeps/fair_stairs.sh            # OUT defaults to results/sweeps/fair-stairs
#   AGENTS=pmfsm-reflex,pmtg experiments/sweeps/fair_stairs.sh   # a subset first (same runs, same folders)
#   TASK=train-flat OUT=... experiments/sweeps/fair_stairs.sh      # another training task (fair_flat.sh)
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
COMMIT=806441bcfd60559901fac85c10cd58bb642867e9
FROZEN=${FROZEN:-$REPO/../frozen-${COMMIT:0:7}}
OUT=${OUT:-$REPO/results/sweeps/fair-stairs}
[ -d "$FROZEN" ] || git -C "$REPO" worktree add --detach "$FROZEN" "$COMMIT"
[ "$(git -C "$FROZEN" rev-parse HEAD)" = "$COMMIT" ] || { echo "$FROZEN is not at $COMMIT" >&2; exit 1; }
cd "$FROZEN"
PYTHONPATH="$FROZEN" python -m pmfsm sweep --agents "${AGENTS:-pmfsm-reflex,pmtg,pmfsm,pmtg-contact}" \
    --tasks "${TASK:-train-stairs}" --seeds "${SEEDS:-0-4}" --cpus-per-run 1 --episodes 20 --out "$OUT"
