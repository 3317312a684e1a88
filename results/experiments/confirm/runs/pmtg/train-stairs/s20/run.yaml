id: 0d77b527799e5b98
arm: pmtg
agent: pmtg
task:
  name: train-stairs.yaml
  sha256: 51cf2a3d571cb4aac0438da600477ed63c2d112e35aa4728d14d588d98157d08
gait:
  name: trot.yaml
  sha256: 600c097b5861a132dd7e675088d9126e267e94501686cca5724de69e1e16c8a5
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
seed: 20
code: f6fca26a939d37e7bc2e1e13b2559c411555652c
