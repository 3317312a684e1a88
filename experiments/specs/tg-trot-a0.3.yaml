# Range parity ablation (issue 18): the stock PMTG trot (gaits/tg/trot.yaml) with A in [0, 0.3], not [0, 0.6].
# Equations: docs/runtime.md ("Trajectory generator"); from ../shared/reference/pmtg.md.
name: trot
legs: [FL, FR, RL, RR]
offsets: {FL: 0.0, FR: 0.5, RL: 0.5, RR: 0.0}  # fraction of the period
swing_stance_ratio: 1.0   # r: phase speed in swing / in stance
alpha: 0.5                # swing s = A (c_s + alpha cos phi)
swing_center: 0.0         # c_s
a_stance: -0.02           # extension e = h + A a sin phi; a in stance (phi < pi)
a_swing: 0.9              # a in swing (phi >= pi): foot lift
hip_per_extension: 0.5    # hip = hip0 - s - 0.5 e
knee_per_extension: 1.0   # knee = knee0 + e
center: nominal           # (hip0, knee0) = the robot's home pose (A1: 0.9, -1.8)
modulation:
  f: {min: 1.0, max: 3.0}   # Hz
  A: {min: 0.0, max: 0.3}   # range parity: at most 0.27 rad of knee lift, as the stock FSM's nominal
  h: {min: -0.2, max: 0.2}  # centre extension, rad of knee (+ = longer leg)
feedback_scale: 0.2       # rad per unit raw action, hip and knee
