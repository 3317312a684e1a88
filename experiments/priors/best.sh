#!/usr/bin/env bash
# Each family's best open-loop point per test task: the 3x3x3 grid of constant raw rho
# (`pmfsm prior --levels 3`, scenario seed 10000, 20 episodes a point:
# results/priors/<agent>-<task>-grid.json, run here when missing), then the grid's best
# point again on scenario seeds 10000 and 10001, 20 episodes each: the protocol the trained
# agents are scored with (`pmfsm table --scenario-seeds 0,1 --episodes 20`). Writes
# results/priors/<agent>-<task>.json, the files `pmfsm table --priors results/priors` reads.
#   experiments/priors/best.sh                  # STR (the grids are committed)
#   TASKS="vel per" experiments/priors/best.sh  # the flat-ground claims (a grid is ~20 min)
set -euo pipefail
cd "$(dirname "$0")/../.."
for task in ${TASKS:-str}; do
  for agent in pmtg pmfsm pmfsm-reflex; do
    grid=results/priors/$agent-$task-grid.json
    [ -f "$grid" ] || pmfsm prior --agent $agent --task $task --levels 3 --episodes 20 --json "$grid"
    out=results/priors/$agent-$task.json
    [ -f "$out" ] && continue
    rho=$(python -c "import json; print(','.join(str(v) for v in json.load(open('$grid'))['best']['rho_raw']))")
    pmfsm prior --agent $agent --task $task --rho "$rho" --seeds 0,1 --episodes 20 --json "$out"
  done
done
