# Variant of train-flat with the randomized v_max in [0.5, 0.9] m/s (the set-up of the
# first Table I). Training on flat ground (the policies of VEL and PER): random velocity profiles,
# pushes up to 10 N horizontal / 30 N vertical, and the sim-to-real randomization
# (dropped control steps, centre-of-mass offset).
name: train-flat-vrand
description: flat training terrain with pushes (F_xy <= 10 N, F_z <= 30 N) and randomization
robot: a1   # envs/robots/a1.yaml (`--robot` overrides it): fall test, stairs width
control_hz: 40
physics_dt: 0.005
episode_seconds: 25
terrain:
  kind: flat
  friction: 0.8
velocity:
  v_max: {min: 0.5, max: 0.9}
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
  drop_probability: 0.05   # per control step: the previous joint targets are held
  com_offset_max: 0.02     # m per axis, trunk centre of mass
