# PMTG trajectory generator whose leg offsets come from a gait spec's matrix: each leg's
# offset is the row where it first swings divided by the number of rows. Construct with
# TrajectoryGenerator(spec, ..., gait=compile_file("gaits/crawl.fsm")).
name: from-gait
legs: [FL, FR, RL, RR]
offsets: gait
alpha: 0.5
a_stance: -0.02
a_swing: 0.9
modulation:
  f: {min: 1.0, max: 3.0}
  A: {min: 0.0, max: 0.6}
  h: {min: -0.2, max: 0.2}
feedback_scale: 0.2
