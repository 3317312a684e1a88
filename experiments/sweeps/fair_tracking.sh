#!/usr/bin/env bash
# The distance-feedback arms of issue 18. The STR success rate (alive and within 0.5 m of the
# profile's distance) is held at 12-14 % by the end-error spread over the 12-18 s hold
# (results/fair/success_margin.md), and nothing the paper's robot observes integrates that
# error: it is told the target speed only. Here the command carries it
# (velocity.distance_feedback): the robot observes, and the paper's speed term rewards
# tracking, v_cmd = clip(v_T + 0.5/s (x_T - D), floor, v_max + 0.2). The same rule for every
# arm; config, budget and network as the fair protocol's. Three settings (FEEDBACK=):
#   stand (default): floor 0, a robot past its target is asked to stand
#                    (envs/variants/train-stairs-tracking.yaml, tested on str-tracking.yaml;
#                    frozen commit 20df0c7, into results/sweeps/fair-tracking);
#   back:            floor -0.2 m/s, it is asked to step back
#                    (train-stairs-tracking-back.yaml, str-tracking-back.yaml;
#                    frozen commit 7df0721, into results/sweeps/fair-tracking-back);
#   sharp:           back, with the speed term 0.2 m/s wide (reward.speed_sigma)
#                    (train-stairs-tracking-sharp.yaml, str-tracking-back.yaml: the same
#                    command; frozen commit 194ef5f, into results/sweeps/fair-tracking-sharp);
#   hold:            back, with a reward term for holding the profile's distance
#                    (reward.distance: 0.6 exp(-(x_T - D)^2 / (2 0.5^2)) per step; the speed
#                    term at the paper's width) (train-stairs-tracking-hold.yaml,
#                    str-tracking-back.yaml; frozen commit d8cb0ec, into
#                    results/sweeps/fair-tracking-hold);
#   stop:            stand, with a stand mode (velocity.stand_below 0: at a command of 0 the
#                    prior's amplitude is held at its range's low end, for every agent and
#                    prior) (train-stairs-tracking-stop.yaml, str-tracking-stop.yaml; frozen
#                    commit 1d54e2a, into results/sweeps/fair-tracking-stop);
#   still:           stop, with the stand mode holding the policy's joint feedback at 0 too
#                    (velocity.stand_holds: [amplitude, feedback]; two stop seeds walked on
#                    past the target on the feedback) (train-stairs-tracking-still.yaml,
#                    str-tracking-still.yaml; frozen commit 2f01732, into
#                    results/sweeps/fair-tracking-still).
# Arms:
#   tracking-pmtg:         PMTG, stock TG (gaits/tg/trot.yaml), the paper's baseline;
#   tracking-level-reflex: PM-FSM-reflex on gaits/trot_level.fsm with UR (the goal's agent);
#   tracking-level:        PM-FSM on gaits/trot_level.fsm.
# Each run is scored by the sweep on the unchanged STR test (eval/str.json) and here on the
# arm's own STR variant (the same courses and profiles, the feedback in the command),
# scenario seeds 0 and 1 (eval/<test>.json, eval/<test>.seed1.json), 20 episodes each. Resumable.
#   SEEDS=0-1 experiments/sweeps/fair_tracking.sh tracking-pmtg & SEEDS=0-1 experiments/sweeps/fair_tracking.sh tracking-level-reflex
#   FEEDBACK=back SEEDS=0-2 experiments/sweeps/fair_tracking.sh tracking-level-reflex
#   experiments/sweeps/fair_tracking.sh score   # the variant-test evals of every finished run
#   FEEDBACK=stop SCORE_ON=still experiments/sweeps/fair_tracking.sh score
#       # setting stop's checkpoints on setting still's test, from its frozen commit (a
#       # diagnostic: the feedback held at a stopped command without retraining)
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
. "$REPO/experiments/sweeps/frozen.sh"
setting() {  # NAME -> its frozen commit, training task, test task (envs/variants/)
    case $1 in
        stand) echo 20df0c725396e4672006ff591f27bf90590f1a5e train-stairs-tracking str-tracking ;;
        back)  echo 7df072134828463e2b72a700f710fcf3dbdeb467 train-stairs-tracking-back str-tracking-back ;;
        sharp) echo 194ef5f5962c742ef1698111a8a4002e3dd64609 train-stairs-tracking-sharp str-tracking-back ;;
        hold)  echo d8cb0ec2efba3b05987dc8769ddd4bc5a94d6e82 train-stairs-tracking-hold str-tracking-back ;;
        stop)  echo 1d54e2ad8c7d05849c2b72d90130404d8cbd0708 train-stairs-tracking-stop str-tracking-stop ;;
        still) echo 2f01732be5ba98fdb670326cc3b59f678a55621f train-stairs-tracking-still str-tracking-still ;;
        *) echo "unknown setting $1 (stand, back, sharp, hold, stop, still)" >&2; return 2 ;;
    esac
}
spec=$(setting "${FEEDBACK:-stand}")
read -r COMMIT TRAIN TEST <<< "$spec"
OUT=${OUT:-$REPO/results/sweeps/fair-${TRAIN#train-stairs-}}  # fair-tracking, fair-tracking-back, ...
if [ -n "${SCORE_ON:-}" ]; then  # score: these runs on another setting's test, with its code
    [ "$*" = score ] || { echo "SCORE_ON scores finished runs: its only arm is score" >&2; exit 2; }
    spec=$(setting "$SCORE_ON")
    read -r COMMIT _ TEST <<< "$spec"
fi
FROZEN=$(frozen_worktree "$COMMIT")
sweep() {  # AGENTS [more pmfsm sweep arguments]
    local agents=$1
    shift
    (cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm sweep experiments/sweeps/tracking.yaml \
        --agents "$agents" --tasks "envs/variants/$TRAIN.yaml" --seeds "${SEEDS:-0-4}" \
        --cpus-per-run 1 --episodes 20 --out "$OUT" "$@")
}
score() {  # the variant-test evals, scenario seeds 0 and 1, of every finished run in OUT
    local run seed out part
    for run in "$OUT"/*/*/s*/; do
        [ -f "$run/eval/str.json" ] || continue   # not finished
        for seed in 0 1; do
            out="$run/eval/$TEST$([ "$seed" = 0 ] || echo ".seed$seed").json"
            part="$run/eval/.$TEST.seed$seed.$$.partial.json"  # $$: two arms may score at once
            [ -f "$out" ] && continue
            echo "eval $run on $TEST, scenario seed $seed" >&2
            (cd "$FROZEN" && PYTHONPATH="$FROZEN" python -m pmfsm eval "$run/latest.pt" \
                --task "envs/variants/$TEST.yaml" --seed "$seed" --episodes 20 \
                --json "$part" > "$run/eval/$TEST.seed$seed.log" 2>&1) \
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
