# pre-commit hooks offered by pmfsm (https://pre-commit.com). In a project's
# .pre-commit-config.yaml:
#   - repo: https://github.com/pmfsm/pmfsm
#     rev: v0.1.0
#     hooks:
#       - id: pmfsm-check
#       - id: pmfsm-fmt
- id: pmfsm-check
  name: pmfsm compile --check (gait and reflex specs)
  description: Validate PM-FSM gait and reflex specs; fails on any error.
  entry: pmfsm compile --check
  language: python
  files: '(^|/)(gaits|reflexes)/[^/]+\.(fsm|ya?ml)$'
- id: pmfsm-fmt
  name: pmfsm fmt --check (.fsm formatting)
  description: Fail if a .fsm spec is not in canonical form (run `pmfsm fmt` to fix).
  entry: pmfsm fmt --check
  language: python
  files: '\.fsm$'
