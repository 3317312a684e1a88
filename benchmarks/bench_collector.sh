#!/usr/bin/env bash
# frames/s of `pmfsm train` (pmfsm on train-flat, 32768 frames = 4 batches of 64 robots x 128
# steps) with 1 local collector and with 2 Ray collectors; writes results/bench/collector.txt.
# Run from the repository root: bash benchmarks/bench_collector.sh
set -euo pipefail
out=$(mktemp -d)
{
  echo "$ bash benchmarks/bench_collector.sh   # $(nproc)-core CPU, $(date -u +%F), load average $(cut -d' ' -f1-3 /proc/loadavg) at the start"
  for variant in "local configs/ppo.yaml" "ray benchmarks/collector-ray.yaml"; do
    set -- $variant
    cmd="pmfsm train --agent pmfsm --task train-flat --frames 32768 --config $2 --out $out/$1 --no-progress"
    start=$(date +%s.%N)
    python -m pmfsm ${cmd#pmfsm } > "$out/$1.log" 2>&1
    end=$(date +%s.%N)
    python - "$out/$1" "$1" "$cmd" "$start" "$end" <<'PY'
import json, sys
run, name, cmd, start, end = sys.argv[1:]
s = json.load(open(f"{run}/summary.json"))
split = s["time_split_pct"]
print(f"{name:>5}: {s['fps_this_session']:7.0f} frames/s in the training loop "
      f"({s['frames_this_session']} frames in {s['wall_s_this_session']} s; "
      f"command wall {float(end) - float(start):.1f} s with start-up)  "
      f"sim/policy/update {split['sim_s']}/{split['policy_s']}/{split['update_s']} %")
print(f"       $ {cmd.replace(run.rsplit('/', 1)[0], '$TMP')}")
PY
  done
  echo "load average $(cut -d' ' -f1-3 /proc/loadavg) at the end (above 2 on 2 cores: other processes shared the machine)"
} | tee results/bench/collector.txt
rm -rf "$out"
