# Training on a stairs course whose risers reach 10 cm (train-stairs has 5 cm), with pushes
# and the randomization as on train-stairs: where reflexes for early contact should pay
# (experiments/confirm.yaml, issue 41). Everything else is train-stairs.yaml.
name: train-stairs-tall
description: stairs training course with risers up to 10 cm, pushes and randomization
robot: a1   # envs/robots/a1.yaml (`--robot` overrides it): fall test, stairs width
control_hz: 40
physics_dt: 0.005
episode_seconds: 25
terrain:
  kind: stairs
  friction: 0.8
  leg_collisions: true   # thighs and calves hit stair edges too
  stairs:
    flat_before: 0.5      # the first step is within a stride or two of the start
    zone_length: 10.0     # covers the whole target distance (<= 13.2 m)
    max_rise: 0.10
    min_tread: 0.3
    max_tread: 1.0
    flat_after: 4.0
velocity:
  v_max: {min: 0.6, max: 0.6}   # m/s: the paper's v_max
  ramp_up: {min: 1.0, max: 4.0}
  hold: {min: 12.0, max: 18.0}
  ramp_down: {min: 1.0, max: 4.0}
pushes:
  count: [0, 5]
  window: {min: 1.0, max: 23.0}
  duration: {min: 0.1, max: 0.5}
  f_xy_max: 10.0
  f_z_max: 30.0
reward:
  c_tau: 0.0001
  fall_penalty: 0.5
randomization:
  drop_probability: 0.05
  com_offset_max: 0.02
