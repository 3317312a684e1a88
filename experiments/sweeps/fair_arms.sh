#!/usr/bin/env bash
# The two STR arms beside the paper-faithful priors (issue 18 items 3-4), same frozen commit
# and protocol as experiments/sweeps/fair_stairs.sh, seeds 0-4:
#   range parity: PMTG with its foot-lift range cut to the FSM's (A in [0, 0.3] rad,
#                 results/priors/variants/tg-trot-a0.3.yaml);
#   quick trot:   PM-FSM and PM-FSM-reflex on gaits/trot_quick.fsm (f [3, 5] Hz, timeout 1.0);
#   level trot:   PM-FSM-reflex on gaits/trot_level.fsm (the quick trot + roll levelling of
#                 the stance legs, the best open-loop FSM prior: results/priors/README.md)
#                 with UR only (DR cannot fire with timeout 1.0: W401), one run at a time;
#   level-fsm:    PM-FSM (no reflexes) on the same gait, same commit and folder: the pair that
#                 isolates the reflexes on the levelling trot.
#                 806441b has no body inputs in poses, so this arm trains from ea7b4a2,
#                 whose training reproduces 806441b's to the last digit on the paper trot
#                 (first three batches of pmfsm-reflex s0, every logged figure but timings:
#                 results/fair/same-training.txt, experiments/fair/same_training.py).
# The gait text each run used is stored in its checkpoint. Resumable.
#   experiments/sweeps/fair_arms.sh [range|quick|level|level-fsm]   # range and quick by default
#   TASK=train-flat LEVEL_CPUS=1 experiments/sweeps/fair_arms.sh level   # the flat-ground rows (VEL, PER)
#   SEEDS=5 SUFFIX=-s5-9 experiments/sweeps/fair_arms.sh range   # more seeds, into fair-range-parity-s5-9
# Two sweeps side by side share one Ray (two runs at a time on this 2-core machine):
#   ray start --head --num-cpus 2; export RAY_ADDRESS=127.0.0.1:6379
#   TASK=train-flat LEVEL_CPUS=1 fair_arms.sh level & TASK=train-flat LEVEL_CPUS=1 fair_arms.sh level-fsm
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
. "$REPO/experiments/sweeps/frozen.sh"
FROZEN=$(frozen_worktree 806441bcfd60559901fac85c10cd58bb642867e9)
LEVEL_COMMIT=ea7b4a249efd2906dec2eeaf09ea1c2ab5462734
sweep() {  # OUT AGENTS GAIT [more pmfsm sweep arguments]; OUT gets $SUFFIX appended
    local out=$1${SUFFIX:-} agents=$2 gait=$3
    shift 3
    (cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm sweep --agents "$agents" \
        --tasks "${TASK:-train-stairs}" --seeds "${SEEDS:-0-4}" --cpus-per-run 1 --episodes 20 \
        --set "gait.file=$gait" --out "$out" "$@")
}
for arm in "${@:-range quick}"; do
    for a in $arm; do case $a in
        range) sweep "$REPO/results/sweeps/fair-range-parity" pmtg \
                     "$REPO/results/priors/variants/tg-trot-a0.3.yaml" ;;
        quick) sweep "$REPO/results/sweeps/fair-trot-quick" pmfsm-reflex,pmfsm \
                     "$REPO/gaits/trot_quick.fsm" ;;
        level|level-fsm)
               FROZEN=$(FROZEN='' frozen_worktree "$LEVEL_COMMIT")
               if [ "$a" = level ]; then
                   sweep "$REPO/results/sweeps/fair-trot-level" pmfsm-reflex \
                         "$FROZEN/gaits/trot_level.fsm" \
                         --set "reflex.file=$FROZEN/reflexes/upstairs.fsm" --cpus-per-run "${LEVEL_CPUS:-2}"
               else
                   sweep "$REPO/results/sweeps/fair-trot-level" pmfsm \
                         "$FROZEN/gaits/trot_level.fsm" --cpus-per-run "${LEVEL_CPUS:-2}"
               fi ;;
        *) echo "unknown arm $a (range, quick, level, level-fsm)" >&2; exit 2 ;;
    esac; done
done
