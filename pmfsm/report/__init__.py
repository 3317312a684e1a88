"""Eval JSONs pooled per run, and statistics over training seeds, for an experiment's
report (pmfsm/experiment/report.py).

Modules: `aggregate` (a run's eval JSONs read strictly and pooled over scenario seeds),
`stats` (IQM, bootstrap interval, probability of improvement, permutation and sign-flip
tests), `bundle_difference` (a bundle against its checkpoint, episode by episode:
`pmfsm eval CKPT --bundle DIR`). Nothing heavy is imported here.
"""
