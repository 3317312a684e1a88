id: null
arm: pmfsm-level
agent: pmfsm
task:
  name: train-flat.yaml
  sha256: null
gait:
  name: trot_level.fsm
  sha256: 5604137d6c128f219b55eb00464e0e710fa8c9317520284563e71cf8af628cdd
reflexes: []
robot: null
config:
  frames: 2000000
  num_envs: 64
  steps_per_env: 128
  epochs: 5
  minibatch_size: 2048
  learning_rate: 0.0003
  anneal_lr: true
  gamma: 0.99
  gae_lambda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.0
  critic_coeff: 0.5
  loss_critic_type: l2
  max_grad_norm: 0.5
  normalize_advantage: true
  actor_hidden:
  - 128
  - 64
  critic_hidden:
  - 128
  - 64
  activation: tanh
  init_log_std: -1.0
  init_log_std_fsm: null
  normalize_observations: true
  reward_scale: 0.1
  checkpoint_every: 200000
  torch_threads: 1
  collector:
    backend: local
    processes: 1
    ray:
      address: null
      num_collectors: 2
      num_cpus_per_collector: 1.0
seed: 0
code: ea7b4a249efd2906dec2eeaf09ea1c2ab5462734
migrated_from: results/sweeps/fair-trot-level/train-flat/pmfsm/s0-f87444ef
checkpoint: 'policy only: its optimizer state was dropped when the finished run moved
  here; it evaluates the same and cannot be resumed'
trainer:
  agent: pmfsm
  task: train-flat
  seed: 0
  config:
    frames: 2000000
    num_envs: 64
    steps_per_env: 128
    epochs: 5
    minibatch_size: 2048
    learning_rate: 0.0003
    anneal_lr: true
    gamma: 0.99
    gae_lambda: 0.95
    clip_epsilon: 0.2
    entropy_coeff: 0.0
    critic_coeff: 0.5
    loss_critic_type: l2
    max_grad_norm: 0.5
    normalize_advantage: true
    actor_hidden:
    - 128
    - 64
    critic_hidden:
    - 128
    - 64
    activation: tanh
    init_log_std: -1.0
    init_log_std_fsm: null
    normalize_observations: true
    reward_scale: 0.1
    checkpoint_every: 200000
    torch_threads: 1
    collector:
      backend: local
      processes: 1
      ray:
        address: null
        num_collectors: 2
        num_cpus_per_collector: 1.0
  command: pmfsm train --agent pmfsm --task train-flat --seed 0 --frames 2000000 --out
    /work/main/results/sweeps/fair-trot-level/train-flat/pmfsm/s0-f87444ef --config
    /work/main/results/sweeps/fair-trot-level/train-flat/pmfsm/s0-f87444ef/config.yaml
    --no-progress --gait /work/main/../frozen-ea7b4a2/gaits/trot_level.fsm
  provenance:
    pmfsm: 0.1.0
    commit: ea7b4a249efd2906dec2eeaf09ea1c2ab5462734
    dirty: false
    source: /work/frozen-ea7b4a2
    python: 3.11.7
    platform: Linux-6.18.44-fc-v5701-x86_64-with-glibc2.36
    machine: x86_64
    torch: 2.13.0+cpu
    torchrl: 0.15.0
    tensordict: 0.15.7
    mujoco: 4.1.0
    numpy: 2.4.6
    pydantic: 2.14.4
    lark: 1.3.1
summary:
  agent: pmfsm
  task: train-flat
  seed: 0
  frames: 2007040
  frames_this_session: 2007040
  wall_s_this_session: 398.0
  fps_this_session: 5042.8
  time_split_s:
    sim_s: 289.71
    policy_s: 32.56
    update_s: 74.31
  time_split_pct:
    sim_s: 73.1
    policy_s: 8.2
    update_s: 18.7
  final_reward_per_step: 0.5336536765098572
  frames_per_batch: 8192
  num_envs: 64
  processes: 1
