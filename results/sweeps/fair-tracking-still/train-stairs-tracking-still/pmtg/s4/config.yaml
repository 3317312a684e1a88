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
