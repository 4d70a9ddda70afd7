<!-- booster_t1_arms.xml: the Booster T1 humanoid's torso and arms, a third-party robot the arm-chain tests and
     the whole loop are checked on (tests/kinematics/test_arm_chain.cpp, tests/cli/test_cli.cpp). Bodies, joints,
     ranges and inertials are MuJoCo Menagerie's booster_t1/t1.xml (google-deepmind/mujoco_menagerie,
     BSD-3-Clause, Copyright (c) 2024 Google DeepMind), unchanged; the waist and legs are left out, the
     trunk is fixed, meshes are replaced by Menagerie's own collision primitives (cylinders as capsules) and
     the position servos by torque motors. Its joint names mislead on purpose for the reader: Elbow_Pitch turns
     the upper arm about its own axis, Elbow_Yaw bends the elbow. -->
<mujoco model="T1 arms">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001"/>
  <worldbody>
    <body name="Trunk" pos="0 0 .7">
      <inertial pos="0.0551365 -1.42058e-06 0.105062" quat="0.99996 1.40561e-05 -0.00899532 -1.39249e-05" mass="11.7" diaginertia="0.0915404 0.0767787 0.0556055"/>
      <geom size="0.075 0.1 0.15" pos="0.06 0 0.12" type="box"/>
      <!-- the head on its neck (AAHead_yaw, then Head_pitch): a neck the headset aims (docs/xr.md) -->
      <body name="H1" pos="0.0625 0 0.243">
        <inertial pos="-0.000508 -0.001403 0.057432" quat="0.763881 -0.0132172 0.00173419 0.645219" mass="0.44391" diaginertia="0.000241549 0.00022351 0.000149941"/>
        <joint name="AAHead_yaw" axis="0 0 1" range="-1.57 1.57"/>
        <body name="H2" pos="0 0 0.06185">
          <inertial pos="0.007802 0.001262 0.098631" quat="0.988453 0.106172 -0.0745686 -0.0782786" mass="0.631019" diaginertia="0.00203553 0.00192467 0.00172381"/>
          <joint name="Head_pitch" axis="0 1 0" range="-0.35 1.22"/>
          <geom size="0.08" pos="0.01 0 0.11"/>
        </body>
      </body>
      <body name="AL1" pos="0.0575 0.1063 0.219" quat="1 0 0.000440565 0">
        <inertial pos="-0.000677 0.044974 0" quat="0.50423 0.495734 -0.50423 0.495734" mass="0.53" diaginertia="0.001367 0.00129329 0.000292711"/>
        <joint name="Left_Shoulder_Pitch" axis="0 1 0" range="-3.31 1.22"/>
        <body name="AL2" pos="0 0.047 0">
          <inertial pos="0.003862 0.037976 0" quat="0.487991 0.511727 -0.487991 0.511727" mass="0.16" diaginertia="0.000401 0.00034538 0.00017662"/>
          <joint name="Left_Shoulder_Roll" axis="1 0 0" range="-1.74 1.57"/>
          <body name="AL3" pos="0.00025 0.0605 0">
            <inertial pos="0 0.085353 -9.9e-05" quat="0.70641 0.707803 0 0" mass="1.02" diaginertia="0.012869 0.012798 0.000620953"/>
            <joint name="Left_Elbow_Pitch" axis="0 1 0" range="-2.27 2.27"/>
            <geom size="0.03 0.075" pos="0 0.05 0" quat="0.707105 0.707108 0 0" type="capsule"/>
            <body name="left_hand_link" pos="0 0.1471 0">
              <inertial pos="-0.000108 0.109573 0.000591" quat="0.707866 0.706347 -5.22939e-05 -0.000214913" mass="0.327214" diaginertia="0.008159 0.00813104 0.000214962"/>
              <joint name="Left_Elbow_Yaw" axis="0 0 1" range="-2.44 0"/>
              <geom size="0.03 0.0875" pos="0 0.13 0" quat="0.707105 0.707108 0 0" type="capsule"/>
            </body>
          </body>
        </body>
      </body>
      <body name="AR1" pos="0.0575 -0.1063 0.219" quat="1 0 0.000440565 0">
        <inertial pos="-0.000677 -0.044974 0" quat="0.50423 0.495734 -0.50423 0.495734" mass="0.53" diaginertia="0.001367 0.00129329 0.000292711"/>
        <joint name="Right_Shoulder_Pitch" axis="0 1 0" range="-3.31 1.22"/>
        <body name="AR2" pos="0 -0.047 0">
          <inertial pos="0.003862 -0.037976 0" quat="0.511727 0.487991 -0.511727 0.487991" mass="0.16" diaginertia="0.000401 0.00034538 0.00017662"/>
          <joint name="Right_Shoulder_Roll" axis="1 0 0" range="-1.57 1.74"/>
          <body name="AR3" pos="0.00025 -0.0605 0">
            <inertial pos="0 -0.085353 -9.9e-05" quat="0.707803 0.70641 0 0" mass="1.02" diaginertia="0.012869 0.012798 0.000620953"/>
            <joint name="Right_Elbow_Pitch" axis="0 1 0" range="-2.27 2.27"/>
            <geom size="0.03 0.075" pos="0 -0.05 0" quat="0.707105 0.707108 0 0" type="capsule"/>
            <body name="right_hand_link" pos="0 -0.1471 0">
              <inertial pos="-0.000108 -0.109573 0.000591" quat="0.706347 0.707866 0.000214913 5.22939e-05" mass="0.327214" diaginertia="0.008159 0.00813104 0.000214962"/>
              <joint name="Right_Elbow_Yaw" axis="0 0 1" range="0 2.44"/>
              <geom size="0.03 0.0875" pos="0 -0.13 0" quat="0.707105 0.707108 0 0" type="capsule"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="AAHead_yaw" ctrlrange="-7 7"/><motor joint="Head_pitch" ctrlrange="-7 7"/>
    <motor joint="Left_Shoulder_Pitch"/><motor joint="Left_Shoulder_Roll"/><motor joint="Left_Elbow_Pitch"/><motor joint="Left_Elbow_Yaw"/>
    <motor joint="Right_Shoulder_Pitch"/><motor joint="Right_Shoulder_Roll"/><motor joint="Right_Elbow_Pitch"/><motor joint="Right_Elbow_Yaw"/>
  </actuator>
</mujoco>
