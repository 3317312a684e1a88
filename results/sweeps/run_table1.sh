#!/usr/bin/env bash
# Table I's training sweep: 4 agents x {train-stairs, train-flat} x seeds 0-4, 2 M frames
# each, on a local Ray cluster (one run per core: 1 CPU and 1 physics thread each).
# Re-running resumes: finished runs are skipped, interrupted ones resume from their last
# checkpoint. Seeds are added in waves so that a stopped sweep leaves every cell with the
# same number of seeds (stairs first: STR is the claim the reflexes exist for).
set -euo pipefail
OUT=${OUT:-results/sweeps/table1}
AGENTS=pmtg,pmtg-contact,pmfsm,pmfsm-reflex
for wave in "train-stairs 0-2" "train-flat 0-2" "train-stairs 0-4" "train-flat 0-4"; do
    set -- $wave
    pmfsm sweep --agents "$AGENTS" --tasks "$1" --seeds "$2" --cpus-per-run 1 --out "$OUT"
done
