#!/usr/bin/env bash
# Short PPO runs on the robots added by robot files (docs/robots.md): the Go1 with the stock
# trot, the hexapod with gaits/hexapod_tripod.fsm; flat training task, 200 k frames each,
# one physics thread, one after the other. Then the curves: python experiments/robots/plot.py
# OUT (default results/robots) is where the runs, logs and curves.png go.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-results/robots}
export PMFSM_SIM_THREADS=1
mkdir -p "$OUT/logs"
nice -n 10 pmfsm train --agent pmfsm --task train-flat --robot go1 --frames 200000 \
    --out "$OUT/go1-pmfsm" --no-progress 2>&1 | tee "$OUT/logs/go1-pmfsm.log"
nice -n 10 pmfsm train --agent pmfsm --task train-flat --robot hexapod --gait hexapod_tripod \
    --frames 200000 --out "$OUT/hexapod-pmfsm" --no-progress \
    2>&1 | tee "$OUT/logs/hexapod-pmfsm.log"
python experiments/robots/plot.py "$OUT"
