#!/usr/bin/env bash
# Issue 18 item 4: open-loop FSM prior candidates on STR, scenario seeds 10000 + 10001,
# 20 episodes each (constant raw rho, no policy), at nice 5 (the machine is shared).
# Each line: NAME then the `pmfsm prior` arguments; writes results/priors/levelling/NAME.json
# (skipped when it exists). The gait and reflex variants are results/priors/variants/*.fsm
# and gaits/trot_level.fsm; the baseline is gaits/trot_quick.fsm with the stock UR. The
# vel/per lines check flat ground against the paper trot with its stock reflexes.
# Tables: python experiments/priors/summarize.py > results/priors/summary.md
set -euo pipefail
cd "$(dirname "$0")/../.."
V=results/priors/variants
UR="--reflex reflexes/upstairs.fsm"
STR="--task str --seeds 0,1 --episodes 20"
VEL="--task vel --seeds 0,1 --episodes 20"  # the goal's "VEL and flat falls not worse"
PER="--task per --seeds 0,1 --episodes 20"
while read -r name args; do
  [ -z "$name" ] && continue
  out=results/priors/levelling/$name.json
  [ -f "$out" ] && continue
  eval "set -- $args"
  echo "$name: $(nice -n 5 pmfsm prior "$@" --json "$out")"
done <<LIST
trot_quick-ur-0_0_0 --agent pmfsm-reflex --gait gaits/trot_quick.fsm $UR $STR --rho 0,0,0
trot_quick-ur-1_0_0 --agent pmfsm-reflex --gait gaits/trot_quick.fsm $UR $STR --rho 1,0,0
trot_quick-ur-0_0_1 --agent pmfsm-reflex --gait gaits/trot_quick.fsm $UR $STR --rho 0,0,1
trot_quick-ux-0_0_0 --agent pmfsm-reflex --gait gaits/trot_quick.fsm --reflex $V/ur-retract.fsm $STR --rho 0,0,0
trot_level-rp10-ur-0_0_0 --agent pmfsm-reflex --gait $V/trot_level-rp10.fsm $UR $STR --rho 0,0,0
trot_level-r15-ur-0_0_0 --agent pmfsm-reflex --gait $V/trot_level-r15.fsm $UR $STR --rho 0,0,0
trot_level-r25-ur-0_0_0 --agent pmfsm-reflex --gait $V/trot_level-r25.fsm $UR $STR --rho 0,0,0
trot-stock-vel-0_0_0 --agent pmfsm-reflex $VEL --rho 0,0,0
trot_quick-ur-vel-0_0_0 --agent pmfsm-reflex --gait gaits/trot_quick.fsm $UR $VEL --rho 0,0,0
trot_level-r15-ur-vel-0_0_0 --agent pmfsm-reflex --gait $V/trot_level-r15.fsm $UR $VEL --rho 0,0,0
trot-stock-per-0_0_0 --agent pmfsm-reflex $PER --rho 0,0,0
trot_quick-ur-per-0_0_0 --agent pmfsm-reflex --gait gaits/trot_quick.fsm $UR $PER --rho 0,0,0
trot_level-r15-ur-per-0_0_0 --agent pmfsm-reflex --gait $V/trot_level-r15.fsm $UR $PER --rho 0,0,0
LIST
