"""Table I and sweep aggregates over training seeds (`pmfsm table`, `pmfsm sweep`).

Modules: `aggregate` (the one aggregator: eval JSONs read, cells over seeds, probabilities
of improvement), `stats` (IQM, bootstrap interval, probability of improvement,
permutation test), `table` (Table I from a sweep's run folders), `render` (Table I's and a
sweep's markdown), `curves` (the learning curves), `bundle_difference` (a bundle against
its checkpoint, episode by episode: `pmfsm eval CKPT --bundle DIR`). Nothing heavy is
imported here.
"""
