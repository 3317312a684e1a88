#!/usr/bin/env bash
# Open-loop FSM prior variants on STR (20 episodes, scenario seed 10000): each gait variant
# with no reflex (pmfsm) and the stock reflexes (the late-contact DR only with the stock
# trot: it did worse), at the nominal rho and
# at the stock FSM's best grid point (f at the top of its range). tolerance 0.15 alone did
# worse than the stock gait, so its combinations with a shorter timeout were not run.
# Writes results/priors/variants/<gait>-<reflexes>-<rho>.json.
set -euo pipefail
cd "$(dirname "$0")/../.."
V=results/priors/variants
for gait in gaits/trot.fsm $V/trot-t1.fsm $V/trot-tol015.fsm $V/trot-f35.fsm $V/trot-f35-t1.fsm; do
  g=$(basename "$gait" .fsm)
  for rho in 0,0,0 1,0,0; do
    for arm in none stock; do
      out=$V/$g-$arm-${rho//,/_}.json
      [ -f "$out" ] && continue
      case $arm in
        none) args=(--agent pmfsm) ;;
        stock) args=(--agent pmfsm-reflex) ;;
        late) args=(--agent pmfsm-reflex --reflex reflexes/upstairs.fsm --reflex $V/dr-late.fsm) ;;
      esac
      echo "$g $arm rho $rho: $(pmfsm prior "${args[@]}" --gait "$gait" --task str --rho "$rho" --episodes 20 --json "$out")"
    done
  done
done
# The quick trot (gaits/trot_quick.fsm, = trot-f35-t1) at its nominal rho with UR alone and
# with a DR whose dwell fits its 2-step retraction (the stock DR never fires there:
# `pmfsm compile gaits/trot_quick.fsm --check --reflex downstairs` says W401).
for arm in ur ur-dr1; do
  out=$V/trot_quick-$arm-0_0_0.json
  [ -f "$out" ] && continue
  dr=(); [ $arm = ur-dr1 ] && dr=(--reflex $V/dr-dwell1.fsm)
  echo "trot_quick $arm rho 0,0,0: $(pmfsm prior --agent pmfsm-reflex --gait gaits/trot_quick.fsm --reflex reflexes/upstairs.fsm "${dr[@]}" --task str --rho 0,0,0 --episodes 20 --json "$out")"
done
