#!/usr/bin/env bash
# The two STR arms beside the paper-faithful priors (issue 18 items 3-4), same frozen commit
# and protocol as experiments/sweeps/fair_stairs.sh, seeds 0-4:
#   range parity: PMTG with its foot-lift range cut to the FSM's (A in [0, 0.3] rad,
#                 results/priors/variants/tg-trot-a0.3.yaml);
#   quick trot:   PM-FSM and PM-FSM-reflex on gaits/trot_quick.fsm (f [3, 5] Hz, timeout 1.0).
# The gait text each run used is stored in its checkpoint. Resumable.
#   experiments/sweeps/fair_arms.sh [range|quick]   # both by default
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
COMMIT=806441bcfd60559901fac85c10cd58bb642867e9
FROZEN=${FROZEN:-$REPO/../frozen-${COMMIT:0:7}}
[ -d "$FROZEN" ] || git -C "$REPO" worktree add --detach "$FROZEN" "$COMMIT"
[ "$(git -C "$FROZEN" rev-parse HEAD)" = "$COMMIT" ] || { echo "$FROZEN is not at $COMMIT" >&2; exit 1; }
sweep() {  # OUT AGENTS GAIT
    (cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm sweep --agents "$2" --tasks train-stairs \
        --seeds "${SEEDS:-0-4}" --cpus-per-run 1 --episodes 20 --set "gait.file=$3" --out "$1")
}
for arm in "${@:-range quick}"; do
    for a in $arm; do case $a in
        range) sweep "$REPO/results/sweeps/fair-range-parity" pmtg \
                     "$REPO/results/priors/variants/tg-trot-a0.3.yaml" ;;
        quick) sweep "$REPO/results/sweeps/fair-trot-quick" pmfsm-reflex,pmfsm \
                     "$REPO/gaits/trot_quick.fsm" ;;
        *) echo "unknown arm $a (range, quick)" >&2; exit 2 ;;
    esac; done
done
