#!/usr/bin/env bash
# The distance-feedback arm of issue 18. The STR success rate (alive and within 0.5 m of the
# profile's distance) is held at 12-14 % by the end-error spread over the 12-18 s hold
# (results/fair/success_margin.md), and nothing the paper's robot observes integrates that
# error: it is told the target speed only. Here the command carries it
# (velocity.distance_feedback, envs/variants/train-stairs-tracking.yaml): the robot observes,
# and the paper's speed term rewards tracking, v_cmd = clip(v_T + 0.5/s (x_T - D), 0, v_max + 0.2).
# The same rule for every arm; config, budget and network as the fair protocol's.
#   tracking-pmtg:         PMTG, stock TG (gaits/tg/trot.yaml), the paper's baseline;
#   tracking-level-reflex: PM-FSM-reflex on gaits/trot_level.fsm with UR (the goal's agent);
#   tracking-level:        PM-FSM on gaits/trot_level.fsm.
# From the frozen commit 20df0c7 (the feedback's commit). Each run is scored by the sweep on
# the unchanged STR test (eval/str.json) and here on envs/variants/str-tracking.yaml (the same
# courses and profiles, the feedback in the command), scenario seeds 0 and 1
# (eval/str-tracking.json, eval/str-tracking.seed1.json), 20 episodes each. Resumable.
#   SEEDS=0-1 experiments/sweeps/fair_tracking.sh tracking-pmtg & SEEDS=0-1 experiments/sweeps/fair_tracking.sh tracking-level-reflex
#   experiments/sweeps/fair_tracking.sh score   # the str-tracking evals of every finished run
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
. "$REPO/experiments/sweeps/frozen.sh"
FROZEN=$(frozen_worktree 20df0c725396e4672006ff591f27bf90590f1a5e)
OUT=${OUT:-$REPO/results/sweeps/fair-tracking}
sweep() {  # AGENTS [more pmfsm sweep arguments]
    local agents=$1
    shift
    (cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm sweep experiments/sweeps/tracking.yaml \
        --agents "$agents" --tasks envs/variants/train-stairs-tracking.yaml --seeds "${SEEDS:-0-4}" \
        --cpus-per-run 1 --episodes 20 --out "$OUT" "$@")
}
score() {  # the str-tracking evals, scenario seeds 0 and 1, of every finished run in OUT
    local run seed out part
    for run in "$OUT"/*/*/s*/; do
        [ -f "$run/eval/str.json" ] || continue   # not finished
        for seed in 0 1; do
            out="$run/eval/str-tracking$([ "$seed" = 0 ] || echo ".seed$seed").json"
            part="$run/eval/.str-tracking.seed$seed.$$.partial.json"  # $$: two arms may score at once
            [ -f "$out" ] && continue
            echo "eval $run on str-tracking, scenario seed $seed" >&2
            (cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm eval "$run/latest.pt" \
                --task envs/variants/str-tracking.yaml --seed "$seed" --episodes 20 \
                --json "$part" > "$run/eval/str-tracking.seed$seed.log" 2>&1) \
                && mv "$part" "$out" || { echo "failed: $run (see its eval log)" >&2; rm -f "$part"; }
        done
    done
}
for arm in "${@:-tracking-pmtg tracking-level-reflex}"; do
    for a in $arm; do case $a in
        tracking-pmtg)  sweep pmtg ;;
        tracking-level-reflex) sweep pmfsm-reflex --set "gait.file=$FROZEN/gaits/trot_level.fsm" \
                                     --set "reflex.file=$FROZEN/reflexes/upstairs.fsm" ;;
        tracking-level) sweep pmfsm --set "gait.file=$FROZEN/gaits/trot_level.fsm" ;;
        score) ;;
        *) echo "unknown arm $a (tracking-pmtg, tracking-level-reflex, tracking-level, score)" >&2; exit 2 ;;
    esac; done
done
score
