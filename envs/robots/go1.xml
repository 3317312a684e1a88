<!--
  Unitree Go1 for pmfsm, written from the robot's published figures (MuJoCo Menagerie's
  unitree_go1, BSD-3): 12.8 kg; thigh and calf 0.213 m each; foot sphere r 0.023; joint
  ranges abduction +-0.863, hip -0.686 .. 4.501, knee -2.818 .. -0.888 rad; position servos
  kp 100 N·m/rad, +-23.7 N·m (abduction, hip) and +-35.55 N·m (knee); standing pose every
  leg (0, 0.9, -1.8) rad. Primitive geometry only, the A1 model's conventions (a1.xml:
  contacts, solver, servos). Units: m, kg, kg·m², rad, N·m, s.

  Legs and actuators are declared in the published order FR, FL, RR, RL: the robot file
  (go1.yaml) addresses every part by name, so the env's leg order (go1.yaml's) need not
  match the MJCF's.

  Home pose: every leg (0, 0.9, -1.8) as published, with the trunk at 0.29 m, not the
  published 0.27 m: with 0.213 m thigh and calf the feet hang 2 * 0.213 * cos 0.9 = 0.265 m
  below the hips, plus the 0.023 m foot radius; at 0.27 m the feet would start 1.8 cm in
  the floor (pmfsm.envs.robot checks the feet touch at the home pose).
-->
<mujoco model="go1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" cone="pyramidal" impratio="1"
          noslip_iterations="1"/>
  <size memory="4M"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <default>
    <default class="go1">
      <geom contype="0" conaffinity="0" friction="0.8" rgba="0.3 0.3 0.32 1"/>
      <joint damping="2" armature="0.01" frictionloss="0.2"/>
      <position kp="100" forcerange="-23.7 23.7"/>
      <default class="abduction">
        <joint axis="1 0 0" range="-0.863 0.863" damping="1"/>
        <position ctrlrange="-0.863 0.863"/>
      </default>
      <default class="hip">
        <joint axis="0 1 0" range="-0.686 4.501"/>
        <position ctrlrange="-0.686 4.501"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-2.818 -0.888"/>
        <position ctrlrange="-2.818 -0.888" forcerange="-35.55 35.55"/>
      </default>
      <default class="collide">
        <geom contype="1" conaffinity="0" condim="3" rgba="0.2 0.2 0.25 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.023" pos="0 0 -0.213" contype="1" conaffinity="0" condim="3"
              rgba="0.1 0.1 0.1 1"/>
        <site type="sphere" size="0.028" pos="0 0 -0.213" rgba="0 0 0 0"/>
      </default>
    </default>
    <default class="terrain">
      <geom contype="0" conaffinity="1" condim="3" friction="0.8"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.3 0.35" rgb2="0.3 0.35 0.4"
             width="300" height="300" mark="edge" markrgb="0.2 0.25 0.3"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="step" rgba="0.55 0.5 0.45 1"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" class="terrain" type="plane" size="0 0 0.05" material="grid"/>

    <body name="trunk" pos="0 0 0.29" childclass="go1">
      <freejoint name="root"/>
      <inertial pos="0.0223 0.002 -0.0005" quat="-0.00342 0.7052 0.00011 0.709" mass="5.204"
                diaginertia="0.0716565 0.0630105 0.0168101"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <geom name="trunk" class="collide" type="box" size="0.125 0.04 0.057"/>
      <geom type="cylinder" size="0.058 0.125" pos="0 0.04 0" zaxis="1 0 0"/>
      <geom type="cylinder" size="0.058 0.125" pos="0 -0.04 0" zaxis="1 0 0"/>
      <camera name="track" mode="trackcom" pos="0.4 -1.6 0.6" xyaxes="1 0 0 0 0.35 1"/>

      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="-0.0049166 0.00762615 -8.865e-05" mass="0.68" diaginertia="0.000734 0.000468 0.000399"/>
        <joint name="FR_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 -0.045 0" zaxis="0 1 0"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.00304722 0.019315 -0.0305004" mass="1.009" diaginertia="0.00479 0.00461 0.000709"/>
          <joint name="FR_thigh_joint" class="hip"/>
          <geom type="capsule" size="0.015" fromto="0 0 0 -0.02 0 -0.16"/>
          <geom type="capsule" size="0.015" fromto="-0.02 0 -0.16 0 0 -0.213"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.00429862 0.000976676 -0.146197" mass="0.195862" diaginertia="0.0015 0.00148 3.58e-05"/>
            <joint name="FR_calf_joint" class="knee"/>
            <geom type="capsule" size="0.01" fromto="0 0 0 0.02 0 -0.13"/>
            <geom type="capsule" size="0.01" fromto="0.02 0 -0.13 0 0 -0.213"/>
            <geom name="FR_foot" class="foot"/>
            <site name="FR_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="-0.0049166 -0.00762615 -8.865e-05" mass="0.68" diaginertia="0.000734 0.000468 0.000399"/>
        <joint name="FL_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 0.045 0" zaxis="0 1 0"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="-0.00304722 -0.019315 -0.0305004" mass="1.009" diaginertia="0.00479 0.00461 0.000709"/>
          <joint name="FL_thigh_joint" class="hip"/>
          <geom type="capsule" size="0.015" fromto="0 0 0 -0.02 0 -0.16"/>
          <geom type="capsule" size="0.015" fromto="-0.02 0 -0.16 0 0 -0.213"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.00429862 0.000976676 -0.146197" mass="0.195862" diaginertia="0.0015 0.00148 3.58e-05"/>
            <joint name="FL_calf_joint" class="knee"/>
            <geom type="capsule" size="0.01" fromto="0 0 0 0.02 0 -0.13"/>
            <geom type="capsule" size="0.01" fromto="0.02 0 -0.13 0 0 -0.213"/>
            <geom name="FL_foot" class="foot"/>
            <site name="FL_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0.0049166 0.00762615 -8.865e-05" mass="0.68" diaginertia="0.000734 0.000468 0.000399"/>
        <joint name="RR_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 -0.045 0" zaxis="0 1 0"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.00304722 0.019315 -0.0305004" mass="1.009" diaginertia="0.00479 0.00461 0.000709"/>
          <joint name="RR_thigh_joint" class="hip"/>
          <geom type="capsule" size="0.015" fromto="0 0 0 -0.02 0 -0.16"/>
          <geom type="capsule" size="0.015" fromto="-0.02 0 -0.16 0 0 -0.213"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.00429862 0.000976676 -0.146197" mass="0.195862" diaginertia="0.0015 0.00148 3.58e-05"/>
            <joint name="RR_calf_joint" class="knee"/>
            <geom type="capsule" size="0.01" fromto="0 0 0 0.02 0 -0.13"/>
            <geom type="capsule" size="0.01" fromto="0.02 0 -0.13 0 0 -0.213"/>
            <geom name="RR_foot" class="foot"/>
            <site name="RR_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0.0049166 -0.00762615 -8.865e-05" mass="0.68" diaginertia="0.000734 0.000468 0.000399"/>
        <joint name="RL_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 0.045 0" zaxis="0 1 0"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="-0.00304722 -0.019315 -0.0305004" mass="1.009" diaginertia="0.00479 0.00461 0.000709"/>
          <joint name="RL_thigh_joint" class="hip"/>
          <geom type="capsule" size="0.015" fromto="0 0 0 -0.02 0 -0.16"/>
          <geom type="capsule" size="0.015" fromto="-0.02 0 -0.16 0 0 -0.213"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.00429862 0.000976676 -0.146197" mass="0.195862" diaginertia="0.0015 0.00148 3.58e-05"/>
            <joint name="RL_calf_joint" class="knee"/>
            <geom type="capsule" size="0.01" fromto="0 0 0 0.02 0 -0.13"/>
            <geom type="capsule" size="0.01" fromto="0.02 0 -0.13 0 0 -0.213"/>
            <geom name="RL_foot" class="foot"/>
            <site name="RL_foot" class="foot"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="FR_hip" joint="FR_hip_joint" class="abduction"/>
    <position name="FR_thigh" joint="FR_thigh_joint" class="hip"/>
    <position name="FR_calf" joint="FR_calf_joint" class="knee"/>
    <position name="FL_hip" joint="FL_hip_joint" class="abduction"/>
    <position name="FL_thigh" joint="FL_thigh_joint" class="hip"/>
    <position name="FL_calf" joint="FL_calf_joint" class="knee"/>
    <position name="RR_hip" joint="RR_hip_joint" class="abduction"/>
    <position name="RR_thigh" joint="RR_thigh_joint" class="hip"/>
    <position name="RR_calf" joint="RR_calf_joint" class="knee"/>
    <position name="RL_hip" joint="RL_hip_joint" class="abduction"/>
    <position name="RL_thigh" joint="RL_thigh_joint" class="hip"/>
    <position name="RL_calf" joint="RL_calf_joint" class="knee"/>
  </actuator>

  <sensor>
    <touch name="FR_touch" site="FR_foot"/>
    <touch name="FL_touch" site="FL_foot"/>
    <touch name="RR_touch" site="RR_foot"/>
    <touch name="RL_touch" site="RL_foot"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0.29 1 0 0 0  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8" ctrl="0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8"/>
  </keyframe>
</mujoco>
