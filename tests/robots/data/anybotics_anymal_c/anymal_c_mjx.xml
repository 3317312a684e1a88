<mujoco model="anymal_c">
  <compiler angle="radian" meshdir="assets" texturedir="assets" autolimits="true"/>

  <option iterations="1" ls_iterations="4" solver="Newton" cone="pyramidal" impratio="100">
    <flag eulerdamp="disable"/>
  </option>

  <default>
    <material specular="0" shininess="0.25"/>
    <default class="anymal_c">
      <joint damping="1"/>
      <default class="visual">
        <geom type="mesh" contype="0" conaffinity="0" group="2"/>
        <default class="visual_zflip">
          <geom quat="0 0 0 1"/>
        </default>
      </default>
      <default class="collision">
        <geom group="3" type="capsule"/>
        <default class="foot">
          <geom type="sphere" size="0.03" pos="0 0 0.02325" priority="1" solimp="0.015 1 0.031" solref="0.02 1"
            condim="3" friction="0.8 0.02 0.01"/>
        </default>
      </default>
      <default class="affine">
        <position kp="100" ctrlrange="-6.28 6.28" forcerange="-80 80"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="black_plastic" rgba="0.007 0.007 0.007 1"/>
    <material name="green" rgba="0.052 0.178 0.033 1"/>
    <material name="red" rgba="0.178 0.006 0.005 1"/>
    <material name="yellow" rgba="0.178 0.119 0.006 1"/>
    <material name="lwl" rgba="0.8 0.8 0.8 1"/>

  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.62" quat="0 0 0 1" childclass="anymal_c">
      <camera name="track" pos="0 -2.5 0" xyaxes="1 0 0 0 1 5" mode="trackcom"/>
      <freejoint/>
      <inertial mass="19.2035" pos="0.0025 0 0.0502071" quat="0.5 0.5 0.5 0.5"
        diaginertia="0.639559 0.624031 0.217374"/>
      <body name="LF_HIP" pos="0.2999 0.104 0" quat="0.258819 0.965926 0 0">
        <inertial mass="2.781" pos="0.0566606 -0.015294 -0.00829784" quat="-0.127978 0.709783 -0.135278 0.679359"
          diaginertia="0.00585729 0.00491868 0.00329081"/>
        <joint name="LF_HAA" axis="1 0 0" range="-0.72 0.49"/>
        <body name="LF_THIGH" pos="0.0599 -0.0725816 -0.041905" quat="0.183013 -0.683013 0.683013 0.183013">
          <inertial mass="3.071" pos="0.0308147 4.64995e-05 -0.245696" quat="0.993166 -0.00515309 -0.0806592 0.0841972"
            diaginertia="0.03025 0.0298943 0.00418465"/>
          <joint name="LF_HFE" axis="1 0 0" range="-9.42478 9.42478"/>
          <body name="LF_SHANK" pos="0.1003 0 -0.285">
            <inertial mass="0.58842" pos="0.005462 -0.0612528 -0.0806598"
              quat="0.992934 -0.115904 -0.00105487 -0.0254421" diaginertia="0.0101637 0.00923838 0.00111927"/>
            <joint name="LF_KFE" axis="1 0 0" range="-9.42478 9.42478"/>
            <geom class="foot" pos="0.01305 -0.08795 -0.31547"/>
          </body>
        </body>
      </body>
      <body name="RF_HIP" pos="0.2999 -0.104 0" quat="0.258819 -0.965926 0 0">
        <inertial mass="2.781" pos="0.0567633 0.015294 -0.00829784" quat="0.13524 0.679072 0.127985 0.710065"
          diaginertia="0.00585928 0.0049205 0.00329064"/>
        <joint name="RF_HAA" axis="1 0 0" range="-0.49 0.72"/>
        <body name="RF_THIGH" pos="0.0599 0.0725816 -0.041905" quat="0.183013 0.683013 0.683013 -0.183013">
          <inertial mass="3.071" pos="0.0308147 4.64995e-05 -0.245696" quat="0.992775 -0.00512735 -0.0806685 0.0886811"
            diaginertia="0.0302511 0.0298933 0.0041845"/>
          <joint name="RF_HFE" axis="-1 0 0" range="-9.42478 9.42478"/>
          <body name="RF_SHANK" pos="0.1003 0 -0.285">
            <inertial mass="0.58842" pos="0.005462 0.0612528 -0.0806598" quat="0.992934 0.115904 -0.00105487 0.0254421"
              diaginertia="0.0101637 0.00923838 0.00111927"/>
            <joint name="RF_KFE" axis="-1 0 0" range="-9.42478 9.42478"/>
            <geom class="foot" pos="0.01305 0.08795 -0.31547"/>
          </body>
        </body>
      </body>
      <body name="LH_HIP" pos="-0.2999 0.104 0" quat="0 0 0.965926 -0.258819">
        <inertial mass="2.781" pos="0.0567633 0.015294 -0.00829784" quat="0.13524 0.679072 0.127985 0.710065"
          diaginertia="0.00585928 0.0049205 0.00329064"/>
        <joint name="LH_HAA" axis="-1 0 0" range="-0.72 0.49"/>
        <body name="LH_THIGH" pos="0.0599 0.0725816 -0.041905" quat="0.183013 0.683013 0.683013 -0.183013">
          <inertial mass="3.071" pos="0.0308147 4.64995e-05 -0.245696" quat="0.992775 -0.00512735 -0.0806685 0.0886811"
            diaginertia="0.0302511 0.0298933 0.0041845"/>
          <joint name="LH_HFE" axis="1 0 0" range="-9.42478 9.42478"/>
          <body name="LH_SHANK" pos="0.1003 0 -0.285">
            <inertial mass="0.58842" pos="0.005462 0.0612528 -0.0806598" quat="0.992934 0.115904 -0.00105487 0.0254421"
              diaginertia="0.0101637 0.00923838 0.00111927"/>
            <joint name="LH_KFE" axis="1 0 0" range="-9.42478 9.42478"/>
            <geom class="foot" pos="0.01305 0.08795 -0.31547"/>
          </body>
        </body>
      </body>
      <body name="RH_HIP" pos="-0.2999 -0.104 0" quat="0 0 -0.965926 -0.258819">
        <inertial mass="2.781" pos="0.0566606 -0.015294 -0.00829784" quat="-0.127978 0.709783 -0.135278 0.679359"
          diaginertia="0.00585729 0.00491868 0.00329081"/>
        <joint name="RH_HAA" axis="-1 0 0" range="-0.49 0.72"/>
        <body name="RH_THIGH" pos="0.0599 -0.0725816 -0.041905" quat="-0.183013 0.683013 -0.683013 -0.183013">
          <inertial mass="3.071" pos="0.0308147 4.64995e-05 -0.245696" quat="0.993166 -0.00515309 -0.0806592 0.0841972"
            diaginertia="0.03025 0.0298943 0.00418465"/>
          <joint name="RH_HFE" axis="-1 0 0" range="-9.42478 9.42478"/>
          <body name="RH_SHANK" pos="0.1003 0 -0.285">
            <inertial mass="0.58842" pos="0.005462 -0.0612528 -0.0806598"
              quat="0.992934 -0.115904 -0.00105487 -0.0254421" diaginertia="0.0101637 0.00923838 0.00111927"/>
            <joint name="RH_KFE" axis="-1 0 0" range="-9.42478 9.42478"/>
            <geom class="foot" pos="0.01305 -0.08795 -0.31547"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="base" body2="LF_THIGH"/>
    <exclude body1="base" body2="RF_THIGH"/>
    <exclude body1="base" body2="LH_THIGH"/>
    <exclude body1="base" body2="RH_THIGH"/>
    <exclude body1="LF_SHANK" body2="RF_SHANK"/>
    <exclude body1="LF_SHANK" body2="LH_SHANK"/>
    <exclude body1="RH_SHANK" body2="RF_SHANK"/>
    <exclude body1="RH_SHANK" body2="LF_SHANK"/>
    <exclude body1="LH_SHANK" body2="RF_SHANK"/>
    <exclude body1="LH_SHANK" body2="RH_SHANK"/>
  </contact>

  <actuator>
    <position class="affine" joint="LF_HAA" name="LF_HAA"/>
    <position class="affine" joint="LF_HFE" name="LF_HFE"/>
    <position class="affine" joint="LF_KFE" name="LF_KFE"/>
    <position class="affine" joint="RF_HAA" name="RF_HAA"/>
    <position class="affine" joint="RF_HFE" name="RF_HFE"/>
    <position class="affine" joint="RF_KFE" name="RF_KFE"/>
    <position class="affine" joint="LH_HAA" name="LH_HAA"/>
    <position class="affine" joint="LH_HFE" name="LH_HFE"/>
    <position class="affine" joint="LH_KFE" name="LH_KFE"/>
    <position class="affine" joint="RH_HAA" name="RH_HAA"/>
    <position class="affine" joint="RH_HFE" name="RH_HFE"/>
    <position class="affine" joint="RH_KFE" name="RH_KFE"/>
  </actuator>

  <!-- A higher standing position -->
  <keyframe>
    <key name="standing"
      qpos="0.0 0.0 0.56 1.0 0.0 0.0 0.0 0.0 0.5235987755982988 -0.7853981 0.0 0.5235987755982988 -0.7853981 0.0 -0.5235987755982988 0.7853981 0.0 -0.5235987755982988 0.7853981"/>
  </keyframe>
</mujoco>
