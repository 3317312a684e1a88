# hex6: a small hexapod of pmfsm's own design (hexapod.xml states every dimension and mass):
# trunk 0.30 x 0.16 x 0.05 m, 1.20 kg; six 3-joint legs (abduction, hip, knee), thigh 0.08 m,
# calf 0.10 m, 0.19 kg each; 2.34 kg in all. The gait gaits/hexapod_tripod.fsm walks it.
# `actuators:` is left out: each joint's one position servo is found in the model.
name: hexapod
description: hex6, a 2.34 kg six-legged robot (18 position-servoed joints), pmfsm's own design
mjcf: hexapod.xml
trunk: base           # body with the free joint
imu: imu              # site on the trunk
home: home            # keyframe: trunk at 0.125 m, every leg (0, 0.9, -1.8)
contact_force: 0.2    # N: a foot touches when its touch sensor reads more (a foot carries ~4-8 N)
legs:
  L1:
    joints: {abduction: L1_abduction, hip: L1_hip, knee: L1_knee}
    foot: L1_foot
    contact: L1_touch
  L2:
    joints: {abduction: L2_abduction, hip: L2_hip, knee: L2_knee}
    foot: L2_foot
    contact: L2_touch
  L3:
    joints: {abduction: L3_abduction, hip: L3_hip, knee: L3_knee}
    foot: L3_foot
    contact: L3_touch
  R1:
    joints: {abduction: R1_abduction, hip: R1_hip, knee: R1_knee}
    foot: R1_foot
    contact: R1_touch
  R2:
    joints: {abduction: R2_abduction, hip: R2_hip, knee: R2_knee}
    foot: R2_foot
    contact: R2_touch
  R3:
    joints: {abduction: R3_abduction, hip: R3_hip, knee: R3_knee}
    foot: R3_foot
    contact: R3_touch
# leg lengths: read from the model (thigh 0.08 m, calf 0.10 m)
fall:
  min_height: 0.06    # m, trunk origin above the terrain (standing: 0.125 m)
  max_tilt_deg: 60
