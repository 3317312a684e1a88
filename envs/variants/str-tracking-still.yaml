# The STR test with the command and the stand mode of train-stairs-tracking-still.yaml
# (velocity.stand_below: 0 m/s, stand_holds: [amplitude, feedback]): the same courses,
# profiles and scoring as STR; the stand mode is the controller's, so it holds for an
# open-loop prior too (which has no feedback: it scores as on str-tracking-stop.yaml).
# The STR test with the command and the stand mode of train-stairs-tracking-stop.yaml
# (velocity.stand_below: 0 m/s): the same courses, profiles and scoring as STR. The stand
# mode is part of the controller under test, so it holds for an open-loop prior too.
# The STR test with the command of train-stairs-tracking.yaml: the same courses, profiles
# and scoring (D capped at the profile's distance, success within 0.5 m of it, falls),
# only the robot is told the distance error through its command. With no policy the
# episodes are STR's own: the command reaches the policy alone.
# STR (paper section IV-A, Fig. testenv): accelerate on flat ground, a zone of random
# steps up and down (rise <= 5 cm between neighbours, tread <= 1 m, full width), then
# flat ground to a stop. No pushes. Metric: distance travelled, capped at the target
# profile's integral (about 10.5 m on average at v_max 0.6 m/s), with falls and success.
name: str-tracking-still
description: random stairs course (rise <= 5 cm, tread <= 1 m), no pushes; distance error in the command; stand mode holding the amplitude and the feedback at a stopped command
robot: a1   # envs/robots/a1.yaml (`--robot` overrides it): fall test, stairs width
control_hz: 40
physics_dt: 0.005
episode_seconds: 25
terrain:
  kind: stairs
  friction: 0.8
  leg_collisions: true   # thighs and calves hit stair edges too
  stairs:                # m, along +x from the start
    flat_before: 0.5      # the first step is within a stride or two of the start
    zone_length: 10.0     # covers the whole target distance (<= 13.2 m)
    max_rise: 0.05
    min_tread: 0.3
    max_tread: 1.0
    flat_after: 4.0
velocity:
  distance_feedback:   # the command carries the distance error (docs/environments.md)
    gain: 0.5          # 1/s: a 1 m deficit asks for 0.5 m/s more
    headroom: 0.2      # m/s: the command stays within [0, v_max + 0.2]
  stand_below: 0.0     # m/s: at a command of 0, A is held at its range's low end (docs/environments.md)
  stand_holds: [amplitude, feedback]   # and the policy's joint feedback at 0
  v_max: {min: 0.6, max: 0.6}   # m/s: the paper's v_max
  ramp_up: {min: 1.0, max: 4.0}
  hold: {min: 12.0, max: 18.0}
  ramp_down: {min: 1.0, max: 4.0}
reward:
  c_tau: 0.0001
  fall_penalty: 0.5
