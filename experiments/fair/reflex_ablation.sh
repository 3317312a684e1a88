#!/usr/bin/env bash
# Issue 18: what the reflexes do to the trained FSM policies on STR. Each fair-stairs
# checkpoint (results/sweeps/fair-stairs, seeds 0-4) is scored with other reflexes than it
# trained with (`pmfsm eval --no-reflexes` / `--reflex`), on scenario seed 10000 with 20
# episodes, as its committed eval/str.json; the pairs are read by reflex_ablation.py.
#   as-trained  PM-FSM-reflex s2 with this checkout's code (does it reproduce eval/str.json?)
#   none        PM-FSM-reflex with no reflexes (the policy sees the reflex state stay 0)
#   stock       PM-FSM with the stock UR + DR (blind to them, as PM-FSM always is)
#   no-raise    PM-FSM-reflex with UR minus its carried lift and rear bend
#               (experiments/fair/variants/upstairs-no-raise.fsm) + the stock DR
# Writes results/fair/ablation/<agent>-s<seed>-<variant>.json; existing files are kept.
#   experiments/fair/reflex_ablation.sh [VARIANT ...]     # default: all four, in that order
set -euo pipefail
cd "$(dirname "$0")/../.."
SWEEP=${SWEEP:-results/sweeps/fair-stairs/train-stairs}
OUT=${OUT:-results/fair/ablation}
SEEDS=${SEEDS:-0 1 2 3 4}
mkdir -p "$OUT"
score() {  # agent seed variant flags...
  local agent=$1 seed=$2 variant=$3 json="$OUT/$1-s$2-$3.json"
  shift 3
  [ -f "$json" ] && return 0
  python -m pmfsm eval "$SWEEP/$agent/s$seed/latest.pt" --task str --episodes 20 --scenario-seed 0 \
      --json "$json" "$@"
}
for variant in ${@:-as-trained none stock no-raise}; do
  case $variant in
    as-trained) score pmfsm-reflex 2 as-trained ;;
    none) for s in $SEEDS; do score pmfsm-reflex "$s" none --no-reflexes; done ;;
    stock) for s in $SEEDS; do score pmfsm "$s" stock --reflex upstairs --reflex downstairs; done ;;
    no-raise) for s in $SEEDS; do
        score pmfsm-reflex "$s" no-raise --reflex experiments/fair/variants/upstairs-no-raise.fsm \
            --reflex downstairs; done ;;
    *) echo "unknown variant $variant (as-trained, none, stock, no-raise)" >&2; exit 2 ;;
  esac
done
