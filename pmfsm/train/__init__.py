"""PPO training, checkpoints, evaluation and Table I (docs/training.md).

Modules: `config` (typed hyper-parameters, no torch), `networks` (actor, critic, observation
normaliser), `ppo` (the training loop), `checkpoint` (atomic save, validated load),
`evaluate` (E_v, D, video, foot plot), `table` (Table I and learning curves), `distributed`
(Ray collectors), `specs` (the spec files a run uses, stored as text). Nothing heavy is
imported here.
"""
