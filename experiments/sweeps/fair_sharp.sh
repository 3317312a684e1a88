#!/usr/bin/env bash
# The success-directed pilot of issue 18: the STR success rate of the levelling arms is held
# at 12-13 % by how evenly they hold the target speed over the hold phase (results/fair/
# success_margin.md), and the paper's speed term (width v_max = 0.6 m/s) charges a
# 0.09 m/s error about 1 %. This arm trains on envs/variants/train-stairs-sharp.yaml (the
# same course with reward.speed_sigma 0.15 m/s) and is scored on the unchanged STR test:
#   sharp-pmtg:  PMTG, stock TG (gaits/tg/trot.yaml), the paper's baseline;
#   sharp-level: PM-FSM on gaits/trot_level.fsm, the best STR arm under the paper's reward.
# Both from the frozen commit 08ee8d6, whose training equals 806441b's (PMTG) and ea7b4a2's
# (PM-FSM on trot_level) to the last digit on this machine with speed_sigma unset
# (results/fair/same-training.txt), so the twin of each run under the paper's reward is the
# committed seed of the same arm. Same config, budget, 20 STR episodes; resumable.
#   SEEDS=0 experiments/sweeps/fair_sharp.sh sharp-pmtg & SEEDS=0 experiments/sweeps/fair_sharp.sh sharp-level
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
. "$REPO/experiments/sweeps/frozen.sh"
FROZEN=$(frozen_worktree 08ee8d6ab4cf09dc35e78ebf89200bab078fd024)
OUT=${OUT:-$REPO/results/sweeps/fair-sharp}
sweep() {  # AGENTS [more pmfsm sweep arguments]
    local agents=$1
    shift
    (cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm sweep experiments/sweeps/sharp.yaml \
        --agents "$agents" --tasks envs/variants/train-stairs-sharp.yaml --seeds "${SEEDS:-0-4}" \
        --cpus-per-run 1 --episodes 20 --out "$OUT" "$@")
}
for arm in "${@:-sharp-pmtg sharp-level}"; do
    for a in $arm; do case $a in
        sharp-pmtg)  sweep pmtg ;;
        sharp-level) sweep pmfsm --set "gait.file=$FROZEN/gaits/trot_level.fsm" ;;
        *) echo "unknown arm $a (sharp-pmtg, sharp-level)" >&2; exit 2 ;;
    esac; done
done
