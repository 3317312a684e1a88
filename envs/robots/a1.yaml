# Unitree A1: the robot of the paper. Model: a1.xml (from Unitree's published A1 figures, MuJoCo Menagerie's unitree_a1).
# Every name is the MJCF's; the legs' order here is the robot's leg order everywhere
# (joint tensors, contact flags, the action's feedback pairs). docs/robots.md.
name: a1
description: Unitree A1, 12.45 kg, 12 position-servoed joints
mjcf: a1.xml
trunk: trunk          # body with the free joint
imu: imu              # site on the trunk
home: home            # keyframe: spawn pose (trunk at 0.27 m) and nominal angles (0, 0.9, -1.8)
contact_force: 1.0    # N: a foot touches when its touch sensor reads more
legs:
  FL:
    joints: {abduction: FL_hip_joint, hip: FL_thigh_joint, knee: FL_calf_joint}
    actuators: {abduction: FL_hip, hip: FL_thigh, knee: FL_calf}
    foot: FL_foot
    contact: FL_touch
  FR:
    joints: {abduction: FR_hip_joint, hip: FR_thigh_joint, knee: FR_calf_joint}
    actuators: {abduction: FR_hip, hip: FR_thigh, knee: FR_calf}
    foot: FR_foot
    contact: FR_touch
  RL:
    joints: {abduction: RL_hip_joint, hip: RL_thigh_joint, knee: RL_calf_joint}
    actuators: {abduction: RL_hip, hip: RL_thigh, knee: RL_calf}
    foot: RL_foot
    contact: RL_touch
  RR:
    joints: {abduction: RR_hip_joint, hip: RR_thigh_joint, knee: RR_calf_joint}
    actuators: {abduction: RR_hip, hip: RR_thigh, knee: RR_calf}
    foot: RR_foot
    contact: RR_touch
# leg lengths: read from the model (thigh 0.2 m hip -> knee, calf 0.2 m knee -> foot)
fall:
  min_height: 0.12    # m, trunk origin above the terrain
  max_tilt_deg: 60
