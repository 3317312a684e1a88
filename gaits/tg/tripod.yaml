# PMTG trajectory generator for a six-legged robot (envs/robots/hexapod.yaml): an
# alternating tripod, L1 R2 L3 in phase and R1 L2 R3 half a period later. The same
# equations as gaits/tg/trot.yaml (docs/runtime.md, "Trajectory generator"); only the legs
# and their phase offsets differ: a TG for k legs is a file.
name: tripod
legs: [L1, L2, L3, R1, R2, R3]
offsets: {L1: 0.0, R2: 0.0, L3: 0.0, R1: 0.5, L2: 0.5, R3: 0.5}  # fraction of the period
swing_stance_ratio: 1.0
alpha: 0.5
swing_center: 0.0
a_stance: -0.02
a_swing: 0.9
hip_per_extension: 0.5
knee_per_extension: 1.0
center: nominal
modulation:
  f: {min: 1.0, max: 3.0}   # Hz
  A: {min: 0.0, max: 0.6}
  h: {min: -0.2, max: 0.2}
feedback_scale: 0.2       # rad per unit raw action, hip and knee
