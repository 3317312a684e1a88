<!--
  "hex6": a small six-legged robot of pmfsm's own design (not a product), primitives only,
  the A1 model's conventions (a1.xml: contacts, solver, position servos).
  Units: m, kg, kg·m², rad, N·m, s.

  Trunk: box 0.30 x 0.16 x 0.05 m, 1.20 kg. Six legs on its sides, hips at
  x = +0.11, 0, -0.11 m, y = +-0.07 m (left L1 L2 L3, right R1 R2 R3, front to rear).
  Per leg three joints, like the quadrupeds' (the kinematics' sagittal leg): abduction
  (about x; hip body 0.05 kg, 0.03 m out), hip (about y; thigh 0.08 m, 0.08 kg), knee
  (about y; calf 0.10 m, 0.06 kg), foot sphere radius 0.012 m. Total 1.20 + 6 x 0.19 =
  2.34 kg. Servos: kp 15 N·m/rad, +-4 N·m (a hobby smart servo's stall torque).

  Home pose: every leg (0, 0.9, -1.8): feet 0.08 cos 0.9 + 0.10 cos 0.9 = 0.112 m below
  the hips, plus the foot radius: trunk at 0.125 m.
-->
<mujoco model="hexapod">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" cone="pyramidal" impratio="1"
          noslip_iterations="1"/>
  <size memory="4M"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <default>
    <default class="hexapod">
      <geom contype="0" conaffinity="0" friction="0.8" rgba="0.4 0.35 0.3 1"/>
      <joint damping="0.3" armature="0.002" frictionloss="0.02"/>
      <position kp="15" forcerange="-4 4"/>
      <default class="abduction">
        <joint axis="1 0 0" range="-0.6 0.6"/>
        <position ctrlrange="-0.6 0.6"/>
      </default>
      <default class="hip">
        <joint axis="0 1 0" range="-1.0 2.6"/>
        <position ctrlrange="-1.0 2.6"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-2.7 -0.3"/>
        <position ctrlrange="-2.7 -0.3"/>
      </default>
      <default class="collide">
        <geom contype="1" conaffinity="0" condim="3" rgba="0.25 0.2 0.2 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.012" pos="0 0 -0.1" contype="1" conaffinity="0" condim="3"
              rgba="0.1 0.1 0.1 1"/>
        <site type="sphere" size="0.016" pos="0 0 -0.1" rgba="0 0 0 0"/>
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

    <body name="base" pos="0 0 0.125" childclass="hexapod">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="1.2" diaginertia="0.0028 0.0093 0.0115"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <geom name="base" class="collide" type="box" size="0.15 0.08 0.025"/>
      <camera name="track" mode="trackcom" pos="0.25 -0.9 0.35" xyaxes="1 0 0 0 0.35 1"/>

      <body name="L1_hip" pos="0.11 0.07 0">
        <inertial pos="0 0.015 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <joint name="L1_abduction" class="abduction"/>
        <geom type="cylinder" size="0.015 0.012" pos="0 0.015 0" zaxis="0 1 0"/>
        <body name="L1_thigh" pos="0 0.03 0">
          <inertial pos="0 0 -0.04" mass="0.08" diaginertia="5e-5 5e-5 5e-6"/>
          <joint name="L1_hip" class="hip"/>
          <geom type="capsule" size="0.008" fromto="0 0 0 0 0 -0.08"/>
          <body name="L1_calf" pos="0 0 -0.08">
            <inertial pos="0 0 -0.05" mass="0.06" diaginertia="5e-5 5e-5 3e-6"/>
            <joint name="L1_knee" class="knee"/>
            <geom type="capsule" size="0.006" fromto="0 0 0 0 0 -0.1"/>
            <geom name="L1_foot" class="foot"/>
            <site name="L1_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="L2_hip" pos="0 0.07 0">
        <inertial pos="0 0.015 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <joint name="L2_abduction" class="abduction"/>
        <geom type="cylinder" size="0.015 0.012" pos="0 0.015 0" zaxis="0 1 0"/>
        <body name="L2_thigh" pos="0 0.03 0">
          <inertial pos="0 0 -0.04" mass="0.08" diaginertia="5e-5 5e-5 5e-6"/>
          <joint name="L2_hip" class="hip"/>
          <geom type="capsule" size="0.008" fromto="0 0 0 0 0 -0.08"/>
          <body name="L2_calf" pos="0 0 -0.08">
            <inertial pos="0 0 -0.05" mass="0.06" diaginertia="5e-5 5e-5 3e-6"/>
            <joint name="L2_knee" class="knee"/>
            <geom type="capsule" size="0.006" fromto="0 0 0 0 0 -0.1"/>
            <geom name="L2_foot" class="foot"/>
            <site name="L2_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="L3_hip" pos="-0.11 0.07 0">
        <inertial pos="0 0.015 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <joint name="L3_abduction" class="abduction"/>
        <geom type="cylinder" size="0.015 0.012" pos="0 0.015 0" zaxis="0 1 0"/>
        <body name="L3_thigh" pos="0 0.03 0">
          <inertial pos="0 0 -0.04" mass="0.08" diaginertia="5e-5 5e-5 5e-6"/>
          <joint name="L3_hip" class="hip"/>
          <geom type="capsule" size="0.008" fromto="0 0 0 0 0 -0.08"/>
          <body name="L3_calf" pos="0 0 -0.08">
            <inertial pos="0 0 -0.05" mass="0.06" diaginertia="5e-5 5e-5 3e-6"/>
            <joint name="L3_knee" class="knee"/>
            <geom type="capsule" size="0.006" fromto="0 0 0 0 0 -0.1"/>
            <geom name="L3_foot" class="foot"/>
            <site name="L3_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="R1_hip" pos="0.11 -0.07 0">
        <inertial pos="0 -0.015 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <joint name="R1_abduction" class="abduction"/>
        <geom type="cylinder" size="0.015 0.012" pos="0 -0.015 0" zaxis="0 1 0"/>
        <body name="R1_thigh" pos="0 -0.03 0">
          <inertial pos="0 0 -0.04" mass="0.08" diaginertia="5e-5 5e-5 5e-6"/>
          <joint name="R1_hip" class="hip"/>
          <geom type="capsule" size="0.008" fromto="0 0 0 0 0 -0.08"/>
          <body name="R1_calf" pos="0 0 -0.08">
            <inertial pos="0 0 -0.05" mass="0.06" diaginertia="5e-5 5e-5 3e-6"/>
            <joint name="R1_knee" class="knee"/>
            <geom type="capsule" size="0.006" fromto="0 0 0 0 0 -0.1"/>
            <geom name="R1_foot" class="foot"/>
            <site name="R1_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="R2_hip" pos="0 -0.07 0">
        <inertial pos="0 -0.015 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <joint name="R2_abduction" class="abduction"/>
        <geom type="cylinder" size="0.015 0.012" pos="0 -0.015 0" zaxis="0 1 0"/>
        <body name="R2_thigh" pos="0 -0.03 0">
          <inertial pos="0 0 -0.04" mass="0.08" diaginertia="5e-5 5e-5 5e-6"/>
          <joint name="R2_hip" class="hip"/>
          <geom type="capsule" size="0.008" fromto="0 0 0 0 0 -0.08"/>
          <body name="R2_calf" pos="0 0 -0.08">
            <inertial pos="0 0 -0.05" mass="0.06" diaginertia="5e-5 5e-5 3e-6"/>
            <joint name="R2_knee" class="knee"/>
            <geom type="capsule" size="0.006" fromto="0 0 0 0 0 -0.1"/>
            <geom name="R2_foot" class="foot"/>
            <site name="R2_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="R3_hip" pos="-0.11 -0.07 0">
        <inertial pos="0 -0.015 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <joint name="R3_abduction" class="abduction"/>
        <geom type="cylinder" size="0.015 0.012" pos="0 -0.015 0" zaxis="0 1 0"/>
        <body name="R3_thigh" pos="0 -0.03 0">
          <inertial pos="0 0 -0.04" mass="0.08" diaginertia="5e-5 5e-5 5e-6"/>
          <joint name="R3_hip" class="hip"/>
          <geom type="capsule" size="0.008" fromto="0 0 0 0 0 -0.08"/>
          <body name="R3_calf" pos="0 0 -0.08">
            <inertial pos="0 0 -0.05" mass="0.06" diaginertia="5e-5 5e-5 3e-6"/>
            <joint name="R3_knee" class="knee"/>
            <geom type="capsule" size="0.006" fromto="0 0 0 0 0 -0.1"/>
            <geom name="R3_foot" class="foot"/>
            <site name="R3_foot" class="foot"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="L1_abduction_servo" joint="L1_abduction" class="abduction"/>
    <position name="L1_hip_servo" joint="L1_hip" class="hip"/>
    <position name="L1_knee_servo" joint="L1_knee" class="knee"/>
    <position name="L2_abduction_servo" joint="L2_abduction" class="abduction"/>
    <position name="L2_hip_servo" joint="L2_hip" class="hip"/>
    <position name="L2_knee_servo" joint="L2_knee" class="knee"/>
    <position name="L3_abduction_servo" joint="L3_abduction" class="abduction"/>
    <position name="L3_hip_servo" joint="L3_hip" class="hip"/>
    <position name="L3_knee_servo" joint="L3_knee" class="knee"/>
    <position name="R1_abduction_servo" joint="R1_abduction" class="abduction"/>
    <position name="R1_hip_servo" joint="R1_hip" class="hip"/>
    <position name="R1_knee_servo" joint="R1_knee" class="knee"/>
    <position name="R2_abduction_servo" joint="R2_abduction" class="abduction"/>
    <position name="R2_hip_servo" joint="R2_hip" class="hip"/>
    <position name="R2_knee_servo" joint="R2_knee" class="knee"/>
    <position name="R3_abduction_servo" joint="R3_abduction" class="abduction"/>
    <position name="R3_hip_servo" joint="R3_hip" class="hip"/>
    <position name="R3_knee_servo" joint="R3_knee" class="knee"/>
  </actuator>

  <sensor>
    <touch name="L1_touch" site="L1_foot"/>
    <touch name="L2_touch" site="L2_foot"/>
    <touch name="L3_touch" site="L3_foot"/>
    <touch name="R1_touch" site="R1_foot"/>
    <touch name="R2_touch" site="R2_foot"/>
    <touch name="R3_touch" site="R3_foot"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0.125 1 0 0 0  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8" ctrl="0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8"/>
  </keyframe>
</mujoco>
