# train-stairs-tracking-stop with a stand mode that holds the joint feedback too
# (velocity.stand_holds: [amplitude, feedback]): where the command the robot observed is 0,
# A is held at its range's low end and the policy's joint feedback at 0, for every agent
# alike. Under train-stairs-tracking-stop two of five PM-FSM-reflex seeds walked on past
# the target with A held at 0, at 0.08-0.14 m/s, on f, h and the joint feedback
# (results/fair/overshoot-tracking-stop.md); here the feedback is closed to them. An open-
# loop prior has no feedback, so it scores here as under train-stairs-tracking-stop.
# train-stairs-tracking with a stand mode (velocity.stand_below: 0 m/s): where the command
# the robot observed is 0, the prior's amplitude A is held at the low end of its range
# whatever the policy asks, for every agent and prior alike. The distance-feedback arms end
# their STR episodes past the target because after the profile stops the policies turn A
# down only to about 0.10 rad, where the open-loop trot_level FSM still walks at 0.21 m/s
# (at A = 0 it walks -0.04 m/s); holding A low at a stopped command, as a walking
# controller's stand mode does, lifted one policy of train-stairs-tracking-sharp from 15 to
# 60 % success on 20 test episodes without retraining (experiments/fair/stand_at_stop.py).
# Here the policies train with it. With the command's floor at 0 it is 0 exactly when the
# robot is at or past the profile's distance (or far enough ahead of it).
# Variant of train-stairs whose command carries the distance error (issue 18's last
# success-directed arm): the robot observes, and the speed term rewards tracking,
# v_cmd = clip(v_T + 0.5/s * (x_T - D), 0, v_max + 0.2 m/s), with x_T the distance the
# profile has integrated to so far and D the distance walked. Nothing else differs.
# Training on the stairs course (the policies of STR), with pushes and the sim-to-real
# randomization as on flat ground.
name: train-stairs-tracking-still
description: stairs training course with pushes and randomization; distance error in the command; stand mode holding the amplitude and the feedback at a stopped command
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
    headroom: 0.2      # m/s: the command stays within [0, v_max + 0.2]
  stand_below: 0.0     # m/s: at a command of 0, A is held at its range's low end (docs/environments.md)
  stand_holds: [amplitude, feedback]   # and the policy's joint feedback at 0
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
