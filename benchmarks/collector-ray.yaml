# configs/ppo.yaml with its frames collected by 2 remote TorchRL collectors on a local Ray
# (results/bench/collector.txt). Each collector simulates 32 of the 64 robots.
frames: 2000000
num_envs: 64
steps_per_env: 128
epochs: 5
minibatch_size: 2048
learning_rate: 3.0e-4
reward_scale: 0.1
checkpoint_every: 200000
torch_threads: 1
collector:
  backend: ray
  ray: {num_collectors: 2, num_cpus_per_collector: 1}
