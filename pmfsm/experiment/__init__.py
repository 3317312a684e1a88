"""Experiment files: declare arms, tests and claims once; run, resume and report them."""
