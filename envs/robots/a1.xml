<!--
  Unitree A1 for pmfsm, written from the robot's published figures (MuJoCo Menagerie's
  unitree_a1, BSD-3, and Unitree's URDF): 12.45 kg; thigh and calf 0.2 m each; foot
  sphere r 0.02; joint ranges abduction +-0.802851, hip -1.0472 .. 4.18879, knee
  -2.69653 .. -0.916298 rad; position servos kp 100 N·m/rad, +-33.5 N·m; standing pose
  trunk at 0.27 m, every leg (0, 0.9, -1.8) rad. The published description names no foot
  geoms and has no sites or sensors: the feet, the IMU site and the touch sensors here are
  pmfsm's. Primitive geometry only. Units: m, kg, kg·m², rad, N·m, s.

  Frames: x forward, y left, z up. Leg order everywhere in pmfsm: FL, FR, RL, RR;
  joints per leg: abduction (*_hip_joint, x), hip (*_thigh_joint, y), knee (*_calf_joint, y).

  Contacts (chosen for speed, measured in benchmarks/bench_physics.py --contacts):
  only the four foot spheres and the trunk box collide, and only with the world
  (class "collide": contype 1 / conaffinity 0; world geoms contype 0 / conaffinity 1);
  every other geom is visual (contype 0 / conaffinity 0). Pyramidal friction cone,
  impratio 1. Friction 0.8 everywhere (MuJoCo takes the larger of the two geoms').
  One noslip iteration: without it the soft contacts let a standing robot's feet creep
  ~3 mm in 2 s (splaying sideways); with it < 0.5 mm.

  Physics: timestep 0.005 s, implicitfast integrator (joint damping and the servos'
  stiffness integrate stably); pmfsm.envs.sim runs 5 substeps per 40 Hz control step
  (10 at 20 Hz).
-->
<mujoco model="a1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" cone="pyramidal" impratio="1"
          noslip_iterations="1"/>
  <size memory="4M"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <default>
    <default class="a1">
      <!-- visual-only by default: no collisions -->
      <geom contype="0" conaffinity="0" friction="0.8" rgba="0.35 0.35 0.4 1"/>
      <joint damping="2" armature="0.01" frictionloss="0.2"/>
      <!-- position servo: kp 100 N·m/rad; the joint damping is the derivative term -->
      <position kp="100" forcerange="-33.5 33.5"/>
      <default class="abduction">
        <joint axis="1 0 0" range="-0.802851 0.802851" damping="1"/>
        <position ctrlrange="-0.802851 0.802851"/>
      </default>
      <default class="hip">
        <joint axis="0 1 0" range="-1.0472 4.18879"/>
        <position ctrlrange="-1.0472 4.18879"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-2.69653 -0.916298"/>
        <position ctrlrange="-2.69653 -0.916298"/>
      </default>
      <default class="collide">
        <geom contype="1" conaffinity="0" condim="3" rgba="0.2 0.2 0.25 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.02" pos="0 0 -0.2" contype="1" conaffinity="0" condim="3"
              rgba="0.1 0.1 0.1 1"/>
        <!-- touch site a little larger than the foot: contact flag = touch > threshold -->
        <site type="sphere" size="0.025" pos="0 0 -0.2" rgba="0 0 0 0"/>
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
    <!-- stairs boxes (terrain_step_*) are added by pmfsm.envs.robot.load_model -->

    <body name="trunk" pos="0 0 0.27" childclass="a1">
      <freejoint name="root"/>
      <inertial pos="0 0.0041 -0.0005" mass="4.713"
                fullinertia="0.0158533 0.0377999 0.0456542 -3.66e-5 -6.11e-5 -2.75e-5"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <geom name="trunk" class="collide" type="box" size="0.125 0.04 0.057"/>
      <geom type="cylinder" size="0.058 0.125" pos="0 0.04 0" zaxis="1 0 0"/>
      <geom type="cylinder" size="0.058 0.125" pos="0 -0.04 0" zaxis="1 0 0"/>
      <camera name="track" mode="trackcom" pos="0.4 -1.6 0.6" xyaxes="1 0 0 0 0.35 1"/>

      <body name="FL_hip" pos="0.183 0.047 0">
        <inertial pos="-0.003311 0.000635 3.1e-5" mass="0.696" diaginertia="0.000808 0.000553 0.000469"/>
        <joint name="FL_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.04 0.04" pos="0 0.055 0" zaxis="0 1 0"/>
        <body name="FL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013" diaginertia="0.00556 0.00514 0.00134"/>
          <joint name="FL_thigh_joint" class="hip"/>
          <geom type="capsule" size="0.015" fromto="0 0 0 -0.02 0 -0.16"/>
          <geom type="capsule" size="0.015" fromto="-0.02 0 -0.16 0 0 -0.2"/>
          <body name="FL_calf" pos="0 0 -0.2">
            <inertial pos="0.00473 0 -0.131975" mass="0.226" diaginertia="0.0034 0.00339 3.55e-5"/>
            <joint name="FL_calf_joint" class="knee"/>
            <geom type="capsule" size="0.01" fromto="0 0 0 0.02 0 -0.13"/>
            <geom type="capsule" size="0.01" fromto="0.02 0 -0.13 0 0 -0.2"/>
            <geom name="FL_foot" class="foot"/>
            <site name="FL_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="FR_hip" pos="0.183 -0.047 0">
        <inertial pos="-0.003311 -0.000635 3.1e-5" mass="0.696" diaginertia="0.000808 0.000553 0.000469"/>
        <joint name="FR_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.04 0.04" pos="0 -0.055 0" zaxis="0 1 0"/>
        <body name="FR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013" diaginertia="0.00556 0.00514 0.00134"/>
          <joint name="FR_thigh_joint" class="hip"/>
          <geom type="capsule" size="0.015" fromto="0 0 0 -0.02 0 -0.16"/>
          <geom type="capsule" size="0.015" fromto="-0.02 0 -0.16 0 0 -0.2"/>
          <body name="FR_calf" pos="0 0 -0.2">
            <inertial pos="0.00473 0 -0.131975" mass="0.226" diaginertia="0.0034 0.00339 3.55e-5"/>
            <joint name="FR_calf_joint" class="knee"/>
            <geom type="capsule" size="0.01" fromto="0 0 0 0.02 0 -0.13"/>
            <geom type="capsule" size="0.01" fromto="0.02 0 -0.13 0 0 -0.2"/>
            <geom name="FR_foot" class="foot"/>
            <site name="FR_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="RL_hip" pos="-0.183 0.047 0">
        <inertial pos="0.003311 0.000635 3.1e-5" mass="0.696" diaginertia="0.000808 0.000553 0.000469"/>
        <joint name="RL_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.04 0.04" pos="0 0.055 0" zaxis="0 1 0"/>
        <body name="RL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013" diaginertia="0.00556 0.00514 0.00134"/>
          <joint name="RL_thigh_joint" class="hip"/>
          <geom type="capsule" size="0.015" fromto="0 0 0 -0.02 0 -0.16"/>
          <geom type="capsule" size="0.015" fromto="-0.02 0 -0.16 0 0 -0.2"/>
          <body name="RL_calf" pos="0 0 -0.2">
            <inertial pos="0.00473 0 -0.131975" mass="0.226" diaginertia="0.0034 0.00339 3.55e-5"/>
            <joint name="RL_calf_joint" class="knee"/>
            <geom type="capsule" size="0.01" fromto="0 0 0 0.02 0 -0.13"/>
            <geom type="capsule" size="0.01" fromto="0.02 0 -0.13 0 0 -0.2"/>
            <geom name="RL_foot" class="foot"/>
            <site name="RL_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="RR_hip" pos="-0.183 -0.047 0">
        <inertial pos="0.003311 -0.000635 3.1e-5" mass="0.696" diaginertia="0.000808 0.000553 0.000469"/>
        <joint name="RR_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.04 0.04" pos="0 -0.055 0" zaxis="0 1 0"/>
        <body name="RR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013" diaginertia="0.00556 0.00514 0.00134"/>
          <joint name="RR_thigh_joint" class="hip"/>
          <geom type="capsule" size="0.015" fromto="0 0 0 -0.02 0 -0.16"/>
          <geom type="capsule" size="0.015" fromto="-0.02 0 -0.16 0 0 -0.2"/>
          <body name="RR_calf" pos="0 0 -0.2">
            <inertial pos="0.00473 0 -0.131975" mass="0.226" diaginertia="0.0034 0.00339 3.55e-5"/>
            <joint name="RR_calf_joint" class="knee"/>
            <geom type="capsule" size="0.01" fromto="0 0 0 0.02 0 -0.13"/>
            <geom type="capsule" size="0.01" fromto="0.02 0 -0.13 0 0 -0.2"/>
            <geom name="RR_foot" class="foot"/>
            <site name="RR_foot" class="foot"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="FL_hip" joint="FL_hip_joint" class="abduction"/>
    <position name="FL_thigh" joint="FL_thigh_joint" class="hip"/>
    <position name="FL_calf" joint="FL_calf_joint" class="knee"/>
    <position name="FR_hip" joint="FR_hip_joint" class="abduction"/>
    <position name="FR_thigh" joint="FR_thigh_joint" class="hip"/>
    <position name="FR_calf" joint="FR_calf_joint" class="knee"/>
    <position name="RL_hip" joint="RL_hip_joint" class="abduction"/>
    <position name="RL_thigh" joint="RL_thigh_joint" class="hip"/>
    <position name="RL_calf" joint="RL_calf_joint" class="knee"/>
    <position name="RR_hip" joint="RR_hip_joint" class="abduction"/>
    <position name="RR_thigh" joint="RR_thigh_joint" class="hip"/>
    <position name="RR_calf" joint="RR_calf_joint" class="knee"/>
  </actuator>

  <sensor>
    <!-- contact flags: normal force (N) on each foot's site -->
    <touch name="FL_touch" site="FL_foot"/>
    <touch name="FR_touch" site="FR_foot"/>
    <touch name="RL_touch" site="RL_foot"/>
    <touch name="RR_touch" site="RR_foot"/>
  </sensor>

  <keyframe>
    <key name="home"
         qpos="0 0 0.27 1 0 0 0  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8"
         ctrl="0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8"/>
  </keyframe>
</mujoco>
