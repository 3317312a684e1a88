#!/usr/bin/env bash
# The push ladder (`pmfsm robustness`) on one agent's train-flat checkpoints of a sweep,
# from the frozen evaluation commit ecc0d9b (as eval_seeds.sh), so that no later code on main
# mixes into a table. One agent per call, so agents can run side by side (one core each);
# merge_ladders.py then joins the agents' files into the robustness.json `pmfsm table` reads
# (an agent found in several files, e.g. seeds 0-4 and 5-9, is pooled over all its runs).
# Skips an agent whose file exists.
#   experiments/sweeps/ladder.sh results/sweeps/fair-flat pmtg results/fair/ladder [REPS]
#   EVAL_COMMIT=<sha> ...   # an arm trained from another frozen commit is scored by that commit
#                           # (fair_arms.sh level: ea7b4a2, whose gait ecc0d9b cannot read)
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
SWEEP=$(cd "$1" && pwd); AGENT=$2; OUT=$3; REPS=${4:-6}
COMMIT=${EVAL_COMMIT:-ecc0d9b8e396df5364c6780a6aae9bda5d8db800}
FROZEN=${FROZEN:-$REPO/../frozen-${COMMIT:0:7}}
[ "$(git -C "$FROZEN" rev-parse HEAD)" = "$COMMIT" ] || { echo "$FROZEN is not at $COMMIT" >&2; exit 1; }
mkdir -p "$OUT"; OUT=$(cd "$OUT" && pwd)
[ -f "$OUT/$AGENT.json" ] && exit 0
ckpts=()
for run in "$SWEEP"/train-flat/"$AGENT"/s*/; do
    [ -f "$run/summary.json" ] && ckpts+=("$run/latest.pt")  # finished runs only
done
[ ${#ckpts[@]} -gt 0 ] || { echo "no finished train-flat run of $AGENT in $SWEEP" >&2; exit 1; }
(cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm robustness "${ckpts[@]}" --reps "$REPS" \
    --json "$OUT/.$AGENT.partial.json") && mv "$OUT/.$AGENT.partial.json" "$OUT/$AGENT.json"
