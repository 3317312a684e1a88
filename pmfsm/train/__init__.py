"""PPO training and checkpoints (docs/training.md).

Modules: `config` (typed hyper-parameters, no torch), `networks` (actor, critic, observation
normaliser), `ppo` (the training entry point), `loop` and `update` (collection and the PPO
update), `run` (a run's folder, collector and files), `progress` (progress.csv, summary),
`checkpoint` (atomic save, validated load), `distributed` (Ray collectors). Evaluation is
pmfsm.evaluate, bundles pmfsm.export, eval pooling and statistics pmfsm.report. Nothing
heavy is imported here.
"""
