# Table I under the fair protocol (the study of issues 11-18, ported from its sweeps).
#
# The four agents of the paper, PMTG with the FSM's foot-lift range (range parity), and the
# levelling trot with and without UR. The paper's tasks and reward, configs/ppo.yaml's one
# rule for all agents, 2 x 20 episodes per test (scenario seeds 0 and 1).
#
# EXPLORATORY: seeds 0-4 first; seeds 5-9 were added only where a pair was still undecided
# at 5 (so some cells have 5 seeds), the levelling trot was chosen after about 40 prior and
# training variants, and no claim is corrected for multiplicity. experiments/confirm.yaml
# tests the orderings this study suggested, declared before its runs, on fresh seeds.
#
# `pmfsm experiment report experiments/table1.yaml` rebuilds the table from the committed
# runs (results/experiments/table1/); tests/experiments/test_table1_report.py checks it cell
# for cell against the table the former table command wrote (now reference-table1.json there).
name: table1
description: >-
  Table I of the paper under the fair protocol, with the range-parity PMTG and the levelling
  trot (exploratory; ported from the fair-* sweeps).
code: 806441bcfd60559901fac85c10cd58bb642867e9
train:
  seeds: 0-9
  config: ppo
arms:
  pmtg: {agent: pmtg, train_on: [train-stairs, train-flat], label: PMTG}
  pmtg-contact: {agent: pmtg-contact, train_on: [train-stairs, train-flat], label: PMTG-contact}
  pmfsm: {agent: pmfsm, train_on: [train-stairs, train-flat], label: PM-FSM}
  pmfsm-reflex: {agent: pmfsm-reflex, train_on: [train-stairs, train-flat], label: PM-FSM-reflex}
  pmtg-a0.3:
    agent: pmtg
    gait: specs/tg-trot-a0.3.yaml   # the TG with its foot-lift range cut to the FSM's
    train_on: [train-stairs]
    label: PMTG, A in [0, 0.3] rad
  pmfsm-level:
    agent: pmfsm
    gait: trot_level
    train_on: [train-stairs, train-flat]
    code: ea7b4a249efd2906dec2eeaf09ea1c2ab5462734   # 806441b has no body inputs in poses
    label: PM-FSM (trot_level)
  pmfsm-reflex-level:
    agent: pmfsm-reflex
    gait: trot_level
    reflexes: [upstairs]
    train_on: [train-stairs, train-flat]
    code: ea7b4a249efd2906dec2eeaf09ea1c2ab5462734
    label: PM-FSM-reflex (trot_level, UR)
tests:
  vel: {task: vel, trained_on: train-flat, episodes: 20, scenario_seeds: [0, 1]}
  per:
    task: per
    trained_on: train-flat
    episodes: 20
    scenario_seeds: [0, 1]
    note: >-
      PER at the paper's forces saturates in this simulator: its pushes reach at most
      10 N x 0.5 s = 5 N s horizontally and 20 N x 0.5 s = 10 N s vertically (envs/per.yaml),
      every stock agent and both open-loop priors reach the 10.49 m cap with no fall, and
      the push ladder's 50 % fall impulse is 35-49 N s. The push ladder (`pushes`) is the
      test that ranks agents on pushes.
  str: {task: str, trained_on: train-stairs, episodes: 20, scenario_seeds: [0, 1]}
  pushes: {task: per, trained_on: train-flat, scenario_seeds: [0], ladder: {kind: push, reps: 3}}
priors:
  levels: 3
  episodes: 20
  scenario_seeds: [0, 1]   # this study chose each prior on the test's own scenarios
claims:
  - {id: paper-vel-fsm-tg, says: pmfsm < pmtg, test: vel, metric: E_v, kind: exploratory}
  - {id: paper-str-fsm-tg, says: pmfsm > pmtg, test: str, kind: exploratory}
  - {id: paper-str-reflex-fsm, says: pmfsm-reflex > pmfsm, test: str, kind: exploratory}
  - {id: range-parity-str, says: pmfsm > pmtg-a0.3, test: str, kind: exploratory}
  - {id: level-str-tg, says: pmfsm-level > pmtg, test: str, kind: exploratory}
