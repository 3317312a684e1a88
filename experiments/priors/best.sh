#!/usr/bin/env bash
# Each family's best open-loop point per test task: the 3x3x3 grid of constant raw rho
# (`pmfsm prior --levels 3`, scenario seed 10000, GRID_EPISODES a point, 20 unless set:
# results/priors/<agent>-<task>-grid.json, run here when missing), then the grid's best
# point again on scenario seeds 10000 and 10001, 20 episodes each: the protocol the trained
# agents are scored with (`pmfsm table --scenario-seeds 0,1 --episodes 20`). Writes
# results/priors/<agent>-<task>.json, the files `pmfsm table --priors results/priors` reads.
#   experiments/priors/best.sh                  # STR (the grids are committed)
#   TASKS="vel per" GRID_EPISODES=10 experiments/priors/best.sh
#       # the flat-ground claims; a flat episode runs its full 25 s, so the selection grid uses
#       # 10 episodes a point (~10 min a grid); the chosen point is still scored on 2 x 20
#   DIR=results/priors/levelling AGENTS=pmfsm-reflex \
#   EXTRA="--gait gaits/trot_level.fsm --reflex reflexes/upstairs.fsm" experiments/priors/best.sh
#       # another prior (any `pmfsm prior` arguments in EXTRA) into its own folder
#   DIR=results/priors/stop TASKS=envs/variants/str-tracking-stop.yaml AGENTS=pmtg experiments/priors/best.sh
#       # a task file: its files are named after the file (pmtg-str-tracking-stop.json)
set -euo pipefail
cd "$(dirname "$0")/../.."
DIR=${DIR:-results/priors}
mkdir -p "$DIR"
for task in ${TASKS:-str}; do
  for agent in ${AGENTS:-pmtg pmfsm pmfsm-reflex}; do
    name=$(basename "$task" .yaml)  # a stock task's name, or a task file's
    grid=$DIR/$agent-$name-grid.json
    # shellcheck disable=SC2086  # EXTRA is a list of arguments
    [ -f "$grid" ] || pmfsm prior --agent $agent --task $task ${EXTRA:-} --levels 3 \
        --episodes ${GRID_EPISODES:-20} --json "$grid"
    out=$DIR/$agent-$name.json
    [ -f "$out" ] && continue
    rho=$(python -c "import json; print(','.join(str(v) for v in json.load(open('$grid'))['best']['rho_raw']))")
    # shellcheck disable=SC2086
    pmfsm prior --agent $agent --task $task ${EXTRA:-} --rho "$rho" --scenario-seeds 0,1 --episodes 20 \
        --json "$out"
  done
done
