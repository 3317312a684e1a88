# A tiny budget for tests and a quick look: a few batches of 4 robots x 32 steps.
frames: 512
num_envs: 4
steps_per_env: 32
epochs: 2
minibatch_size: 64
learning_rate: 3.0e-4
checkpoint_every: 100000  # only latest.pt at this budget
