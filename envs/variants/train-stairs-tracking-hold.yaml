# train-stairs-tracking-back with a reward term for being where the profile is
# (reward.distance: 0.6 * exp(-(x_T - D)^2 / (2 * 0.5^2)) per step, the speed term's height,
# down to 61 % at the success margin of 0.5 m). The distance-feedback arms end their STR
# episodes past the target: they creep on after the profile stops, at 0.10-0.32 m/s, which the
# speed term charges as a small speed error, step by step. The distance term charges the
# error that creep has built up, and so more with every step it goes on; it also raises
# what a fall forfeits. The speed term keeps the paper's width (a narrow one traded the creep
# for falls: train-stairs-tracking-sharp). Nothing else differs from -back.
# train-stairs-tracking with a signed command (floor -0.2 m/s): a robot past its target is
# asked to step back, where train-stairs-tracking asks it to stand. The distance-feedback
# arms there end their STR episodes about 1 m past the target, walked after the profile
# stopped at 0.14-0.19 m/s (results/fair/README.md, "The distance-feedback arms"); a
# negative command makes that creep cost the speed term several times more.
# Variant of train-stairs whose command carries the distance error (issue 18's last
# success-directed arm): the robot observes, and the speed term rewards tracking,
# v_cmd = clip(v_T + 0.5/s * (x_T - D), 0, v_max + 0.2 m/s), with x_T the distance the
# profile has integrated to so far and D the distance walked. Nothing else differs.
# Training on the stairs course (the policies of STR), with pushes and the sim-to-real
# randomization as on flat ground.
name: train-stairs-tracking-hold
description: stairs training course with pushes and randomization; signed distance error in the command, a reward for holding the profile's distance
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
    max_rise: 0.05
    min_tread: 0.3
    max_tread: 1.0
    flat_after: 4.0
velocity:
  distance_feedback:   # the command carries the distance error (docs/environments.md)
    gain: 0.5          # 1/s: a 1 m deficit asks for 0.5 m/s more
    headroom: 0.2      # m/s: the command stays within [-0.2, v_max + 0.2]
    floor: -0.2        # m/s: past the target, the robot is asked to step back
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
  distance:          # the profile's distance so far minus the walked, m (docs/environments.md)
    weight: 0.6      # per step: the speed term's height, v_max
    sigma: 0.5       # m: the success margin
randomization:
  drop_probability: 0.05
  com_offset_max: 0.02
