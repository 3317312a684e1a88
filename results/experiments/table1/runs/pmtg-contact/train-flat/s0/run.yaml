id: null
arm: pmtg-contact
agent: pmtg-contact
task:
  name: train-flat.yaml
  sha256: null
gait: null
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
code: 806441bcfd60559901fac85c10cd58bb642867e9
migrated_from: results/sweeps/fair-flat/train-flat/pmtg-contact/s0
checkpoint: 'policy only: its optimizer state was dropped when the finished run moved
  here; it evaluates the same and cannot be resumed'
trainer:
  agent: pmtg-contact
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
  command: pmfsm train --agent pmtg-contact --task train-flat --seed 0 --frames 2000000
    --out /work/main/results/sweeps/fair-flat/train-flat/pmtg-contact/s0 --config
    /work/main/results/sweeps/fair-flat/train-flat/pmtg-contact/s0/config.yaml --no-progress
  provenance:
    pmfsm: 0.1.0
    commit: 806441bcfd60559901fac85c10cd58bb642867e9
    dirty: false
    source: /work/frozen-806441b
    python: 3.11.7
    platform: Linux-6.18.44-fc-v2771-x86_64-with-glibc2.36
    machine: x86_64
    torch: 2.13.0+cpu
    torchrl: 0.15.0
    tensordict: 0.15.7
    mujoco: 4.1.0
    numpy: 2.4.6
    pydantic: 2.14.4
    lark: 1.3.1
summary:
  agent: pmtg-contact
  task: train-flat
  seed: 0
  frames: 2007040
  frames_this_session: 2007040
  wall_s_this_session: 948.24
  fps_this_session: 2116.6
  time_split_s:
    sim_s: 736.34
    policy_s: 82.77
    update_s: 125.72
  time_split_pct:
    sim_s: 77.9
    policy_s: 8.8
    update_s: 13.3
  final_reward_per_step: 0.5343465805053711
  frames_per_batch: 8192
  num_envs: 64
  processes: 1
