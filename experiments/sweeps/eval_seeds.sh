#!/usr/bin/env bash
# The fair protocol scores every checkpoint on two scenario seeds (docs/training.md): the
# sweep's own eval is scenario seed 0 (eval/<test>.json); this adds seed 1
# (eval/<test>.seed1.json) for every finished run of a sweep folder, from a frozen worktree of
# one named evaluation commit (ecc0d9b: the training commit 806441b's eval, plus provenance
# and action_usage in the JSON; on seed 0 it reproduces the training commit's episodes to the
# last digit, eval/str.main-code.json), so that no later code on main mixes into a table.
# Idempotent: runs already scored are skipped.
#   experiments/sweeps/eval_seeds.sh results/sweeps/fair-stairs str [SEED] [EPISODES]
#   EVAL_COMMIT=<sha> ...   # an arm trained from another frozen commit is scored by that
#                           # commit (fair_arms.sh level: ea7b4a2, whose gait ecc0d9b cannot read)
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
SWEEP=$(cd "$1" && pwd); TEST=$2; SEED=${3:-1}; EPISODES=${4:-20}
COMMIT=${EVAL_COMMIT:-ecc0d9b8e396df5364c6780a6aae9bda5d8db800}
FROZEN=${FROZEN:-$REPO/../frozen-${COMMIT:0:7}}
[ "$(git -C "$FROZEN" rev-parse HEAD)" = "$COMMIT" ] || { echo "$FROZEN is not at $COMMIT" >&2; exit 1; }
for run in "$SWEEP"/*/*/s*/; do
    [ -f "$run/eval/$TEST.json" ] || continue          # not finished (or not this test)
    out="$run/eval/$TEST.seed$SEED.json"; part="$run/eval/.$TEST.seed$SEED.partial.json"
    [ -f "$out" ] && continue
    echo "eval $run on $TEST, scenario seed $SEED" >&2
    (cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm eval "$run/latest.pt" --task "$TEST" \
        --seed "$SEED" --episodes "$EPISODES" --json "$part" > "$run/eval/$TEST.seed$SEED.log" 2>&1) \
        && mv "$part" "$out" || { echo "failed: $run (see its eval log)" >&2; rm -f "$part"; }
done
