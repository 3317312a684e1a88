id: 704deb2e9567d757
arm: pmfsm-level
agent: pmfsm
task:
  name: train-stairs-tall.yaml
  sha256: 3541ba475dd90d18d93e092675c19a19ded11b5b403b7eca763ed05e7c01f61d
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
  normalize_observations: true
  reward_scale: 0.1
  checkpoint_every: 200000
  torch_threads: 1
  collector:
    backend: local
    processes: 1
seed: 22
code: f6fca26a939d37e7bc2e1e13b2559c411555652c
