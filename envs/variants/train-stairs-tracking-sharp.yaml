# train-stairs-tracking-back with the speed term's width at 0.2 m/s (reward.speed_sigma)
# in place of the paper's v_max = 0.6. With the command's floor at -0.2 m/s, neither the
# distance feedback (train-stairs-tracking) nor the floor (-back) stopped the trained
# agents creeping on at 0.14 m/s after the profile's stop, which a 0.6 m/s-wide term
# hardly charges: against a -0.2 m/s command, creeping earns 85 % of the speed term and
# standing 95 % at the paper's width; at 0.2 m/s 24 % and 61 %, stepping back all of it
# (results/fair/README.md, "The distance-feedback arms").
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
name: train-stairs-tracking-sharp
description: stairs training course with pushes and randomization; signed distance error in the command, speed term 0.2 m/s wide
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
  speed_sigma: 0.2   # m/s (the paper's: v_max)
randomization:
  drop_probability: 0.05
  com_offset_max: 0.02
