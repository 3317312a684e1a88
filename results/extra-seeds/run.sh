#!/usr/bin/env bash
# A second training seed for the four agents on train-flat (VEL and PER), to see how much
# of Table I's ordering survives a change of seed. Writes results/extra-seeds/<task>/<agent>-s<S>.json.
# Usage: bash results/extra-seeds/run.sh [SEED]   (about 20 min on the 2-core CPU machine)
set -euo pipefail
cd "$(dirname "$0")/../.."
seed=${1:-1}
for agent in pmtg pmtg-contact pmfsm pmfsm-reflex; do
  out=results/runs/extra-seeds/train-flat/$agent-s$seed
  if [ ! -f "$out/summary.json" ]; then  # written when a run completes
    pmfsm train --agent "$agent" --task train-flat --seed "$seed" --out "$out" --no-progress \
      $([ -f "$out/latest.pt" ] && echo --resume)
  fi
  ckpt=results/extra-seeds/checkpoints/$agent-s$seed.pt  # committed, small
  mkdir -p "$(dirname "$ckpt")" && cp "$out/latest.pt" "$ckpt"
  for task in vel per; do
    mkdir -p results/extra-seeds/$task
    pmfsm eval "$ckpt" --task $task --episodes 10 --seed 0 \
      --json results/extra-seeds/$task/$agent-s$seed.json
  done
done
