#!/usr/bin/env bash
# The distance-feedback arms' analysis files (results/fair/README.md, "The distance-feedback
# arms"), regenerated from the committed runs: for each setting (FEEDBACK= of
# experiments/sweeps/fair_tracking.sh) the pair with its priors, the arms against the paper's
# command on plain STR, success by margin, learning curves and the sweep's status; then the
# settings against each other. Run from the repository root with the project installed:
#   experiments/fair/tracking_analysis.sh [stand back sharp hold stop still]
# (overshoot.py reads the checkpoints and takes minutes; its calls are in the README.)
set -euo pipefail
cd "$(dirname "$0")/../.."
P=results/priors/tracking
S=results/sweeps
F=results/fair
scored() {  # RUNS TEST: has any run in RUNS its evals on TEST?
    compgen -G "$1/*/*/s*/eval/$2.seed1.json" > /dev/null
}
for setting in "${@:-stand back sharp hold stop still}"; do
    for name in $setting; do
        case $name in  # the suffix of train-stairs-tracking*, and the test twin
            stand) v=""; test=str-tracking ;;
            back|sharp|hold) v="-$name"; test=str-tracking-back ;;
            stop|still) v="-$name"; test=str-tracking-$name ;;
            *) echo "unknown setting $name (stand, back, sharp, hold, stop, still)" >&2; exit 2 ;;
        esac
        runs=$S/fair-tracking$v
        scored "$runs" "$test" || { echo "skip $name: no run in $runs is scored yet" >&2; continue; }
        tests="--tests train-stairs-tracking$v=$test"
        priors=""  # each arm that has scored runs here, beside its open-loop prior
        # the priors on the test (the stand mode acts on a prior too: its own, searched again)
        if [ "$name" = stop ] || [ "$name" = still ]; then
            files="pmfsm-reflex=$P/../$name/trot_level/pmfsm-reflex-$test.json pmtg=$P/../$name/pmtg-$test.json"
            files="$files pmfsm=$P/../$name/trot_level/pmfsm-$test.json"  # (still only)
        else
            files="pmfsm-reflex=$P/pmfsm-reflex-trot_level-str-tracking.json pmtg=$P/pmtg-str-tracking.json"
            files="$files pmfsm=$P/pmfsm-trot_level-str-tracking.json"
        fi
        for arm in $files; do
            if compgen -G "$runs/*/${arm%%=*}/s*/eval/$test.seed1.json" > /dev/null; then
                priors="$priors --prior $arm"
            fi
        done
        python experiments/sweeps/compare.py "$runs" "$runs" $tests --test "$test" \
            --scenario-seeds 0,1 --cross $priors --json "$F/tracking$v-pair.json" > "$F/tracking$v-pair.txt"
        python experiments/sweeps/compare.py $S/fair-trot-level "$runs" $tests --test str \
            --test-b "$test" --scenario-seeds 0,1 --cross \
            --json "$F/tracking$v-vs-level.json" > "$F/tracking$v-vs-level.txt"
        python experiments/sweeps/compare.py $S/fair-stairs,$S/fair-stairs-s5-9 "$runs" $tests \
            --test str --test-b "$test" --scenario-seeds 0,1 --cross \
            --json "$F/tracking$v-vs-stock.json" > "$F/tracking$v-vs-stock.txt"
        python experiments/fair/success_margin.py "$runs" $tests --scenario-seeds 0,1 \
            --out "$F/tracking$v-success.md" > /dev/null
        python experiments/sweeps/curve_stats.py "$runs" --per-seed $tests > "$F/curves-tracking$v.txt"
        if [ "$name" = still ]; then  # where the falls are, now that the overshoots are gone
            python experiments/fair/falls_where.py "$runs" $tests --scenario-seeds 0,1 \
                --out "$F/falls-where-tracking$v.md" > /dev/null
        fi
        python experiments/sweeps/sweep_status.py "$runs" > "$runs/status.txt"
    done
done
# the settings against each other: the same agents, each on its own test twin
versus() {  # A B (settings' suffixes, "" for stand) and their tests
    local a=${1#-}
    a=${a:-stand}
    python experiments/sweeps/compare.py "$S/fair-tracking$1" "$S/fair-tracking$2" \
        --tests "train-stairs-tracking$1=$3" --tests "train-stairs-tracking$2=$4" \
        --test "$3" --test-b "$4" --scenario-seeds 0,1 \
        --json "$F/tracking$2-vs-$a.json" > "$F/tracking$2-vs-$a.txt"
}
versus "" -sharp str-tracking str-tracking-back
if scored $S/fair-tracking-hold str-tracking-back; then
    versus -sharp -hold str-tracking-back str-tracking-back
fi
if scored $S/fair-tracking-stop str-tracking-stop; then  # the same command, with the stand mode
    versus "" -stop str-tracking str-tracking-stop
fi
if scored $S/fair-tracking-still str-tracking-still; then  # the stand mode holding the feedback too
    versus -stop -still str-tracking-stop str-tracking-still
fi
if scored $S/fair-tracking-stop str-tracking-still; then  # stop's checkpoints, the feedback held too
    python experiments/sweeps/compare.py $S/fair-tracking-stop $S/fair-tracking-stop \
        --tests train-stairs-tracking-stop=str-tracking-stop,str-tracking-still \
        --test str-tracking-stop --test-b str-tracking-still --scenario-seeds 0,1 \
        --json "$F/tracking-stop-on-still.json" > "$F/tracking-stop-on-still.txt"
    python experiments/fair/success_margin.py $S/fair-tracking-stop \
        --tests train-stairs-tracking-stop=str-tracking-still --scenario-seeds 0,1 \
        --out "$F/tracking-stop-on-still-success.md" > /dev/null
    python experiments/fair/falls_where.py $S/fair-tracking-stop \
        --tests train-stairs-tracking-stop=str-tracking-stop,str-tracking-still --scenario-seeds 0,1 \
        --out "$F/falls-where-tracking-stop-on-still.md" > /dev/null
fi
