# Upstairs reflex (UR): the YAML twin of upstairs.fsm.
reflex: UR
description: "upstairs: raise the collided leg, retract the others, bend the rear legs, retry"
code: 1
# a contact counts after 0.05 s off the ground and must last 2 control steps
trigger: {event: contact, state: extension, when: before_targets, airborne: 0.05, dwell: 2}
steps:
  - actions:
      - {do: lift, legs: self, by: 0.04}   # m
      - {do: retract, legs: swing}
    exit: targets_reached
  - actions:
      - {do: bend, legs: rear, by: 0.03}   # m
    exit: targets_reached
resume: retry
