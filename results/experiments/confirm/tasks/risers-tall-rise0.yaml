# risers-tall's rung of rise 0 m: str.yaml with its max_rise set (written by pmfsm experiment run; do not edit)
name: str-rise0
description: random stairs course (rise <= 5 cm, tread <= 1 m), no pushes
robot: a1
control_hz: 40
physics_dt: 0.005
episode_seconds: 25
terrain:
  kind: stairs
  friction: 0.8
  leg_collisions: true
  stairs:
    flat_before: 0.5
    zone_length: 10.0
    max_rise: 0.0
    min_tread: 0.3
    max_tread: 1.0
    flat_after: 4.0
velocity:
  v_max:
    min: 0.6
    max: 0.6
  ramp_up:
    min: 1.0
    max: 4.0
  hold:
    min: 12.0
    max: 18.0
  ramp_down:
    min: 1.0
    max: 4.0
reward:
  c_tau: 0.0001
  fall_penalty: 0.5
