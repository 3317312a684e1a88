"""`pmfsm sweep`: many trainings (agents x tasks x seeds x overrides) on Ray, then their
evaluations and one aggregate (docs/training.md, "Sweeps")."""
