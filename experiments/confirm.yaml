# A confirmatory replication on fresh seeds (issue 41), declared before any of its runs.
#
# Protocol: the paper's. Plain vel, per and str tasks, the paper's reward, and
# configs/ppo.yaml's one rule for all agents (docs/training.md). No stand mode, no
# distance command. Training seeds 20-24 and scenario seeds 50, 51 and 60 were used by no
# earlier run or eval. Every knob not named here is the config's, for every arm alike.
#
# Claims: the one-sided exact permutation test over training seeds (5 against 5) on the
# per-checkpoint mean of the metric, Holm-corrected across the six confirmatory claims of
# this file at family-wise alpha 0.05. Each verdict is reported whichever way it falls,
# with success, falls and stalls beside it and each arm beside its own open-loop prior.
#
# What came before (results/README.md): about 60 runs, 8 STR training tasks and 15 sweeps
# of exploration chose these arms; this file tests the orderings that exploration
# suggested, once, on seeds it never saw. The protocol does not change after the first
# result is seen; if something breaks, the whole experiment restarts under a new name.
#
# Evaluation runs after training, from this repository's code; each eval JSON records its
# commit and its scenario-drawing scheme, and one claim's evals all share both (the report
# refuses a mix).
name: confirm
description: >-
  Confirmatory replication of the fair-protocol orderings on fresh seeds, and a riser-height
  ladder with tall-stairs arms that asks where reflexes start to pay.
code: f6fca26a939d37e7bc2e1e13b2559c411555652c   # the fair study's last commit (CI green)
train:
  seeds: 20-24
  config: ppo            # configs/ppo.yaml: 2 M frames, 64 robots, the same exploration std
arms:
  pmtg:
    agent: pmtg
    train_on: [train-stairs, train-flat, ../envs/variants/train-stairs-tall.yaml]
    label: PMTG
  pmfsm-trot:
    agent: pmfsm
    gait: trot             # the paper's trot
    train_on: [train-stairs]
    label: PM-FSM (trot)
  pmfsm-level:
    agent: pmfsm
    gait: trot_level       # the levelling trot: trot_quick + roll levelling of the stance legs
    train_on: [train-stairs, train-flat, ../envs/variants/train-stairs-tall.yaml]
    label: PM-FSM (trot_level)
  pmfsm-reflex-level:
    agent: pmfsm-reflex
    gait: trot_level
    reflexes: [upstairs]   # UR; DR cannot fire with trot_level's timeout 1.0 (W401)
    train_on: [train-stairs, ../envs/variants/train-stairs-tall.yaml]
    label: PM-FSM-reflex (trot_level, UR)
tests:
  str:
    task: str
    trained_on: train-stairs
    episodes: 20
    scenario_seeds: [50, 51]
  vel:
    task: vel
    trained_on: train-flat
    episodes: 20
    scenario_seeds: [50, 51]
  per:                     # reported, not claimed: PER saturates at the paper's forces
    task: per
    trained_on: train-flat
    episodes: 20
    scenario_seeds: [50, 51]
  pushes:                  # the test that ranks agents on pushes
    task: per
    trained_on: train-flat
    scenario_seeds: [60]
    ladder: {kind: push, reps: 6}
  risers:
    task: str
    trained_on: train-stairs
    episodes: 20
    scenario_seeds: [60]
    ladder: {kind: riser, rises: [0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12]}
  risers-tall:
    task: str
    trained_on: train-stairs-tall
    episodes: 20
    scenario_seeds: [60]
    ladder: {kind: riser, rises: [0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12]}
priors:
  levels: 3                # a 3 x 3 x 3 grid of constant rho per arm
  episodes: 16
  scenario_seeds: [900]    # the choice's scenarios; the chosen rho is then scored on each test
claims:
  - id: level-beats-pmtg
    says: pmfsm-level > pmtg
    test: str
    kind: confirmatory
  - id: reflex-level-beats-pmtg
    says: pmfsm-reflex-level > pmtg
    test: str
    kind: confirmatory
  - id: reflexes-help
    says: pmfsm-reflex-level > pmfsm-level
    test: str
    kind: confirmatory
  - id: trot-beats-pmtg
    says: pmfsm-trot > pmtg
    test: str
    kind: confirmatory
  - id: level-tracks-better
    says: pmfsm-level < pmtg
    test: vel
    metric: E_v
    kind: confirmatory
  - id: reflexes-pay-on-tall-risers
    says: pmfsm-reflex-level > pmfsm-level
    test: risers-tall
    rises_from: 0.08       # the mean D over the 8, 10 and 12 cm rungs
    kind: confirmatory
  - id: reflexes-success-tall   # success beside D, not claimed
    says: pmfsm-reflex-level > pmfsm-level
    test: risers-tall
    metric: success
    rises_from: 0.08
    kind: exploratory
