# PPO hyper-parameters for `pmfsm train` (the paper's budget: 2000 rollouts x 25 s x 40 Hz).
# Every key is checked against PPOConfig (pmfsm/train/config.py); unknown keys are refused.
frames: 2000000          # environment steps (control steps at 40 Hz) in all
num_envs: 64             # robots simulated side by side in one batched MuJoCo env
steps_per_env: 128       # control steps per robot per batch -> 8192 frames per batch
epochs: 5                # PPO passes over each batch
minibatch_size: 2048     # frames per gradient step (4 steps per epoch)
learning_rate: 3.0e-4
anneal_lr: true          # linear decay to 0 over the budget
gamma: 0.99
gae_lambda: 0.95
clip_epsilon: 0.2
entropy_coeff: 0.0
critic_coeff: 0.5
loss_critic_type: l2
max_grad_norm: 0.5
normalize_advantage: true
actor_hidden: [128, 64]  # the paper's MLPs
critic_hidden: [128, 64]
activation: tanh
init_log_std: -1.0       # exploration std exp(-1) ~ 0.37 (actions in [-1, 1]), for EVERY
                         # agent: the fair protocol (docs/training.md, "One rule for all
                         # agents"); init_log_std_fsm is left unset so FSM agents get it too
normalize_observations: true
reward_scale: 0.1        # PPO sees r x 0.1: values ~5 instead of ~50, easier for the critic
checkpoint_every: 200000 # frames
torch_threads: 1         # learner threads; MuJoCo steps on its own threads
collector:
  backend: local         # local | ray (docs/training.md)
  processes: 1           # >1: MultiSyncCollector with this many worker processes
