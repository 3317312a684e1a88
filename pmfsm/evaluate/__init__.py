"""Scoring trained policies and priors (docs/training.md, *Evaluation*).

Modules: `episodes` (`pmfsm eval`: a checkpoint's episodes on a test task, E_v, D, video,
foot plot), `metrics` (per-episode scores and their summary), `robustness` and
`robustness_report` (the push ladder, `pmfsm robustness`), `openloop` (the open-loop prior
search, `pmfsm prior`), `bundle_eval` (an exported bundle's controller driving the env,
`pmfsm eval --bundle`). Above pmfsm.train (it loads checkpoints); nothing heavy is imported
here.
"""
