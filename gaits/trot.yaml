# Trot: the paper's gait, the YAML twin of trot.fsm (they compile to identical tables).
gait: trot
legs: [FL, FR, RL, RR]
matrix:
  - T S S T
  - S T T S
durations: {extension: 0.34, retraction: 0.16, support: 0.50}
modulation:
  f: [2.0, 4.0]    # Hz
  A: [0.0, 0.6]    # rad
  h: [0.04, 0.12]  # m
feedback_scale: 0.2  # rad
tolerance: 0.1       # rad
timeout: 2.0         # x a state's ideal steps
constants:
  hip_nom: 0.9
poses:
  extension: {hip: hip_nom - 1.5*A, lift: h}
  retraction: {hip: hip_nom - 0.5*A, lift: -0.05}
  support: {hip: hip_nom + 0.5*A, lift: 0}
