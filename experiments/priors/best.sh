#!/usr/bin/env bash
# Each family's best STR grid point (selected on scenario seed 10000 by `pmfsm prior
# --levels 3`, results/priors/<agent>-str-grid.json), scored again on scenario seeds
# 10000 and 10001, 20 episodes each: the protocol the trained agents are scored with
# (`pmfsm table --scenario-seeds 0,1 --episodes 20`). Writes results/priors/<agent>-str.json,
# the files `pmfsm table --priors results/priors` reads.
set -euo pipefail
cd "$(dirname "$0")/../.."
for agent in pmtg pmfsm pmfsm-reflex; do
  out=results/priors/$agent-str.json
  [ -f "$out" ] && continue
  rho=$(python -c "import json; print(','.join(str(v) for v in json.load(open('results/priors/$agent-str-grid.json'))['best']['rho_raw']))")
  pmfsm prior --agent $agent --task str --rho "$rho" --seeds 0,1 --episodes 20 --json "$out"
done
