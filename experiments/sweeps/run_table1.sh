#!/usr/bin/env bash
# Table I's training sweep: 4 agents x {train-stairs, train-flat} x seeds 0-4, 2 M frames
# each, on a local Ray cluster (one run per core: 1 CPU and 1 physics thread each).
# Re-running resumes: finished runs are skipped, interrupted ones resume from their last
# checkpoint. The sweep's grid runs seeds outermost, so a stopped sweep leaves every cell
# with the same number of seeds, give or take one; stairs seeds 0-2 come first (STR is the
# claim the reflexes exist for), then flat 0-2, then both up to seed 4.
set -euo pipefail
OUT=${OUT:-results/sweeps/table1}
AGENTS=pmtg,pmtg-contact,pmfsm,pmfsm-reflex
status=0  # a failed run doesn't stop the later waves; the script still exits non-zero
for wave in "train-stairs 0-2" "train-flat 0-2" "train-stairs,train-flat 0-4"; do
    set -- $wave
    pmfsm sweep --agents "$AGENTS" --tasks "$1" --seeds "$2" --cpus-per-run 1 --out "$OUT" || status=1
done
exit $status
