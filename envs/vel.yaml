# VEL (paper section IV-A): flat ground, no pushes, random velocity profiles.
# Metric: mean |v_R - v_T| over the episode (instantaneous and stride-averaged).
name: vel
description: flat terrain, random velocity profiles (v_max in [0.5, 0.9] m/s)
robot: a1   # envs/robots/a1.yaml (`--robot` overrides it): fall test, stairs width
control_hz: 40          # 20 is the real-robot setting
physics_dt: 0.005       # s; 5 substeps per control step at 40 Hz
episode_seconds: 25     # 1000 control steps at 40 Hz, then truncated
terrain:
  kind: flat
  friction: 0.8
velocity:               # ramp 0 -> v_max, hold, ramp v_max -> 0, then stand
  v_max: {min: 0.5, max: 0.9}   # m/s
  ramp_up: {min: 1.0, max: 4.0} # s
  hold: {min: 12.0, max: 18.0}  # s
  ramp_down: {min: 1.0, max: 4.0}
reward:
  c_tau: 0.0001         # per (N m)^2 of the 12 actuator torques
  fall_penalty: 0.5
metric:
  kind: velocity_error  # headline: E_v on the stride-averaged velocity (m/s)
  stride_seconds: 0.5   # one ideal trot cycle at f = 2 Hz
