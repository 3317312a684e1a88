# PER (paper section IV-A): flat ground with random pushes on the torso,
# F_xy <= 10 N, F_z <= 20 N. Metric: distance travelled (15 m expected).
name: per
description: flat terrain, random pushes (F_xy <= 10 N, F_z <= 20 N)
robot: a1   # envs/robots/a1.yaml (`--robot` overrides it): fall test, stairs width
control_hz: 40
physics_dt: 0.005
episode_seconds: 25
terrain:
  kind: flat
  friction: 0.8
velocity:
  v_max: {min: 0.6, max: 0.6}   # m/s: the paper's v_max
  ramp_up: {min: 1.0, max: 4.0}
  hold: {min: 12.0, max: 18.0}
  ramp_down: {min: 1.0, max: 4.0}
pushes:
  count: [2, 5]                  # pushes per episode (inclusive)
  window: {min: 2.0, max: 22.0}  # s: start times drawn in here
  duration: {min: 0.1, max: 0.5} # s
  f_xy_max: 10.0                 # N, horizontal, random direction
  f_z_max: 20.0                  # N, vertical, up or down
reward:
  c_tau: 0.0001
  fall_penalty: 0.5
