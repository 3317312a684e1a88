"""Table I and sweep aggregates over training seeds (`pmfsm table`, `pmfsm sweep`).

Modules: `table` (Table I from a sweep's run folders), `table_render` (its markdown and
learning curves), `stats` (IQM, bootstrap interval, probability of improvement,
permutation test). Nothing heavy is imported here.
"""
