<!-- g1.xml: Unitree G1 (29-DOF rev 1.0) upper body with its three-finger Dex3-1 hands, for ulna.
     Written from MuJoCo Menagerie's unitree_g1/g1_with_hands.xml (google-deepmind/mujoco_menagerie, BSD-3-Clause,
     see LICENSE and README.md). Kept bodies, joints and inertials are Menagerie's, unchanged; the legs and the
     three waist joints are removed (pelvis fixed, torso rigid) and every mesh is replaced by capsules, boxes and
     spheres. Include it from a scene. Frames: world X forward, Y to the robot's left, Z up; SI units; radians. -->
<mujoco model="g1_29dof_with_hand_rev_1_0">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="g1">
      <site rgba="1 0 0 1" size="0.01" group="5"/>
      <joint armature="0.01" frictionloss="0.3"/>
      <geom group="1" material="metal"/>
      <!-- contact bits as in models/ulna_robot.xml: 1 world/objects, 2 right arm+hand, 4 left arm+hand, 8 rest -->
      <default class="robot"><geom contype="8" conaffinity="15"/></default>
      <default class="right_arm">
        <geom contype="2" conaffinity="13"/>
        <default class="right_hand"><geom friction="1.6 0.02 0.001" condim="4" material="black"/></default>
      </default>
      <default class="left_arm">
        <geom contype="4" conaffinity="11"/>
        <default class="left_hand"><geom friction="1.6 0.02 0.001" condim="4" material="black"/></default>
      </default>
      <default class="tracker"><site group="3" size="0.012" rgba="0.2 0.8 0.2 0.5"/></default>
      <default class="touch"><site group="3" rgba="1 0.3 0.3 0.3"/></default>
    </default>
  </default>

  <asset>
    <material name="black" rgba="0.2 0.2 0.2 1"/>
    <material name="metal" rgba="0.7 0.7 0.7 1"/>
  </asset>

  <worldbody>
    <!-- Fixed base: no freejoint. z = 0.79 is the pelvis height of Menagerie's "stand" keyframe
         (g1_with_hands.xml: qpos 0 0 0.79, legs straight), i.e. where the pelvis is when G1 stands. -->
    <body name="pelvis" pos="0 0 0.79" childclass="g1">
      <inertial pos="0 0 -0.07605" quat="1 0 -0.000399148 0" mass="3.813" diaginertia="0.010549 0.0093089 0.0079184"/>
      <geom name="pelvis" class="robot" type="box" pos="0 0 -0.07" size="0.06 0.09 0.05" material="black"/>
      <site name="imu_in_pelvis" size="0.01" pos="0.04525 0 -0.08339"/>
      <!-- waist_yaw_link, waist_roll_link, torso_link: Menagerie's hinges waist_yaw_joint, waist_roll_joint and
           waist_pitch_joint are removed; the three bodies are rigid at zero angle. -->
      <body name="waist_yaw_link">
        <inertial pos="0.003494 0.000233 0.018034" quat="0.289697 0.591001 -0.337795 0.672821" mass="0.214"
          diaginertia="0.000163531 0.000107714 0.000102205"/>
        <geom name="waist_yaw_link" class="robot" type="capsule" size="0.045" fromto="0 0 -0.01 0 0 0.03"/>
        <body name="waist_roll_link" pos="-0.0039635 0 0.044">
          <inertial pos="0 2.3e-05 0" quat="0.5 0.5 -0.5 0.5" mass="0.086" diaginertia="8.245e-06 7.079e-06 6.339e-06"/>
          <geom name="waist_roll_link" class="robot" type="sphere" size="0.02"/>
          <body name="torso_link">
            <inertial pos="0.00203158 0.000339683 0.184568" quat="0.999803 -6.03319e-05 0.0198256 0.00131986"
              mass="7.818" diaginertia="0.121847 0.109825 0.0273735"/>
            <geom name="torso" class="robot" type="box" pos="0 0 0.17" size="0.07 0.085 0.15"/>
            <geom name="head" class="robot" type="capsule" size="0.055" fromto="0 0 0.39 0 0 0.44" material="black"/>
            <site name="imu_in_torso" size="0.01" pos="-0.03959 -0.00224 0.14792"/>
            <!-- stereo head camera at the head's D435 (Unitree URDF d435_joint: xyz 0.0576 0.0175 0.4299 in
                 torso_link), 6.5 cm baseline, same orientation as ulna_robot.xml -->
            <camera name="head_left" pos="0.0576235 0.0325 0.42987" xyaxes="0 -1 0 0.766044 0 0.642788" fovy="75"/>
            <camera name="head_right" pos="0.0576235 -0.0325 0.42987" xyaxes="0 -1 0 0.766044 0 0.642788" fovy="75"/>

            <body name="left_shoulder_pitch_link" pos="0.0039563 0.10022 0.24778"
              quat="0.990264 0.139201 1.38722e-05 -9.86868e-05">
              <inertial pos="0 0.035892 -0.011628" quat="0.654152 0.0130458 -0.326267 0.68225" mass="0.718"
                diaginertia="0.000465864 0.000432842 0.000406394"/>
              <joint name="left_shoulder_pitch_joint" axis="0 1 0" range="-3.0892 2.6704"/>
              <geom name="left_shoulder_pitch_link" class="left_arm" type="capsule" size="0.03"
                fromto="-0.01 0.04 -0.01 0.01 0.04 -0.01"/>
              <body name="left_shoulder_roll_link" pos="0 0.038 -0.013831" quat="0.990268 -0.139172 0 0">
                <inertial pos="-0.000227 0.00727 -0.063243" quat="0.701256 -0.0196223 -0.00710317 0.712604" mass="0.643"
                  diaginertia="0.000691311 0.000618011 0.000388977"/>
                <joint name="left_shoulder_roll_joint" axis="1 0 0" range="-1.5882 2.2515"/>
                <geom name="left_shoulder_roll_link" class="left_arm" type="capsule" size="0.03"
                  fromto="-0.004 0.006 -0.038 0 0.00624 -0.1032"/>
                <body name="left_shoulder_yaw_link" pos="0 0.00624 -0.1032">
                  <inertial pos="0.010773 -0.002949 -0.072009" quat="0.716879 -0.0964829 -0.0679942 0.687134"
                    mass="0.734" diaginertia="0.00106187 0.00103217 0.000400661"/>
                  <joint name="left_shoulder_yaw_joint" axis="0 0 1" range="-2.618 2.618"/>
                  <geom name="left_shoulder_yaw_link" class="left_arm" type="capsule" size="0.03"
                    fromto="0 0 0 0.015783 0 -0.080518"/>
                  <body name="left_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 0.004454 -0.010062" quat="0.541765 0.636132 0.388821 0.388129" mass="0.6"
                      diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="left_elbow_joint" axis="0 1 0" range="-1.0472 2.0944"/>
                    <geom name="left_elbow_link" class="left_arm" type="capsule" size="0.028"
                      fromto="0 0 0 0.1 0.00188791 -0.01"/>
                    <body name="left_wrist_roll_link" pos="0.1 0.00188791 -0.01">
                      <inertial pos="0.0171394 0.000537591 4.8864e-07" quat="0.575338 0.411667 -0.574906 0.411094"
                        mass="0.085445" diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="left_wrist_roll_joint" axis="1 0 0" range="-1.97222 1.97222"/>
                      <geom name="left_wrist_roll_link" class="left_arm" type="capsule" size="0.026" fromto="0 0 0 0.038 0 0"/>
                      <!-- the wrist centre: the position of left_wrist_pitch_joint -->
                      <site name="left_tracker" class="tracker" pos="0.038 0 0"/>
                      <body name="left_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 -0.00111685 -0.00111658" quat="0.249998 0.661363 0.293036 0.643608"
                          mass="0.48405" diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="left_wrist_pitch_joint" axis="0 1 0" range="-1.61443 1.61443"/>
                        <geom name="left_wrist_pitch_link" class="left_arm" type="capsule" size="0.026" fromto="0 0 0 0.046 0 0"/>
                        <body name="left_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0885506 0.00212216 -0.000374562" quat="0.487149 0.493844 0.513241 0.505358"
                            mass="0.457415" diaginertia="0.00105989 0.000895419 0.000323842"/>
                          <joint name="left_wrist_yaw_joint" axis="0 0 1" range="-1.61443 1.61443"/>
                          <geom name="left_wrist_yaw_link" class="left_arm" type="capsule" size="0.025" fromto="0 0 0 0.035 0 0"/>
                          <!-- Dex3-1 palm (Menagerie's left_hand_palm_link mesh sits at 0.0415 0.003 0); palm face at -y -->
                          <geom name="left_palm" class="left_hand" type="box" pos="0.0815 0.003 0" size="0.041 0.018 0.04"/>
                          <site name="left_palm_touch" class="touch" type="box" pos="0.0815 -0.015 0" size="0.041 0.006 0.04"/>
                          <site name="left_grasp" class="tracker" pos="0.10 -0.075 0"/>
                          <body name="left_hand_thumb_0_link" pos="0.067 0.003 0">
                            <inertial pos="-0.000884246 -0.00863407 0.000944293"
                              quat="0.462991 0.643965 -0.460173 0.398986" mass="0.0862366"
                              diaginertia="1.6546e-05 1.60058e-05 1.43741e-05"/>
                            <joint name="left_hand_thumb_0_joint" axis="0 1 0" range="-1.0472 1.0472"/>
                            <geom name="left_hand_thumb_0_link" class="left_hand" type="capsule" size="0.012"
                              fromto="0 0 0 -0.0025 -0.0193 0"/>
                            <body name="left_hand_thumb_1_link" pos="-0.0025 -0.0193 0">
                              <inertial pos="-0.000827888 -0.0354744 -0.0003809"
                                quat="0.685598 0.705471 -0.15207 0.0956069" mass="0.0588507"
                                diaginertia="1.28514e-05 1.22902e-05 5.9666e-06"/>
                              <joint name="left_hand_thumb_1_joint" axis="0 0 1" range="-0.724312 1.0472"/>
                              <!-- Menagerie's own collision box for this link -->
                              <geom name="left_hand_thumb_1_link" class="left_hand" type="box" size="0.01 0.015 0.01"
                                pos="-0.001 -0.032 0"/>
                              <body name="left_hand_thumb_2_link" pos="0 -0.0458 0">
                                <inertial pos="-0.00171735 -0.0262819 0.000107789"
                                  quat="0.703174 0.710977 -0.00017564 -0.00766553" mass="0.0203063"
                                  diaginertia="4.61314e-06 3.86645e-06 1.53495e-06"/>
                                <joint name="left_hand_thumb_2_joint" axis="0 0 1" range="0 1.74533"/>
                                <geom name="left_hand_thumb_2_link" class="left_hand" type="capsule" size="0.009"
                                  fromto="0 0 0 -0.0025 -0.042 0"/>
                                <site name="left_thumb_touch" class="touch" type="ellipsoid" pos="-0.0015 -0.03 0"
                                  size="0.012 0.022 0.012"/>
                              </body>
                            </body>
                          </body>
                          <body name="left_hand_middle_0_link" pos="0.1192 0.0046 -0.0285">
                            <inertial pos="0.0354744 0.000827888 0.0003809" quat="0.391313 0.552395 0.417187 0.606373"
                              mass="0.0588507" diaginertia="1.28514e-05 1.22902e-05 5.9666e-06"/>
                            <joint name="left_hand_middle_0_joint" axis="0 0 1" range="-1.5708 0"/>
                            <geom name="left_hand_middle_0_link" class="left_hand" type="capsule" size="0.01"
                              fromto="0 0 0 0.0458 0 0"/>
                            <body name="left_hand_middle_1_link" pos="0.0458 0 0">
                              <inertial pos="0.0262819 0.00171735 -0.000107789"
                                quat="0.502612 0.491799 0.502639 0.502861" mass="0.0203063"
                                diaginertia="4.61314e-06 3.86645e-06 1.53495e-06"/>
                              <joint name="left_hand_middle_1_joint" axis="0 0 1" range="-1.74533 0"/>
                              <geom name="left_hand_middle_1_link" class="left_hand" type="capsule" size="0.009"
                                fromto="0 0 0 0.042 0 0"/>
                              <site name="left_middle_touch" class="touch" type="ellipsoid" pos="0.03 0 0"
                                size="0.022 0.012 0.012"/>
                            </body>
                          </body>
                          <body name="left_hand_index_0_link" pos="0.1192 0.0046 0.0285">
                            <inertial pos="0.0354744 0.000827888 0.0003809" quat="0.391313 0.552395 0.417187 0.606373"
                              mass="0.0588507" diaginertia="1.28514e-05 1.22902e-05 5.9666e-06"/>
                            <joint name="left_hand_index_0_joint" axis="0 0 1" range="-1.5708 0"/>
                            <geom name="left_hand_index_0_link" class="left_hand" type="capsule" size="0.01"
                              fromto="0 0 0 0.0458 0 0"/>
                            <body name="left_hand_index_1_link" pos="0.0458 0 0">
                              <inertial pos="0.0262819 0.00171735 -0.000107789"
                                quat="0.502612 0.491799 0.502639 0.502861" mass="0.0203063"
                                diaginertia="4.61314e-06 3.86645e-06 1.53495e-06"/>
                              <joint name="left_hand_index_1_joint" axis="0 0 1" range="-1.74533 0"/>
                              <geom name="left_hand_index_1_link" class="left_hand" type="capsule" size="0.009"
                                fromto="0 0 0 0.042 0 0"/>
                              <site name="left_index_touch" class="touch" type="ellipsoid" pos="0.03 0 0"
                                size="0.022 0.012 0.012"/>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>

            <body name="right_shoulder_pitch_link" pos="0.0039563 -0.10021 0.24778"
              quat="0.990264 -0.139201 1.38722e-05 9.86868e-05">
              <inertial pos="0 -0.035892 -0.011628" quat="0.68225 -0.326267 0.0130458 0.654152" mass="0.718"
                diaginertia="0.000465864 0.000432842 0.000406394"/>
              <joint name="right_shoulder_pitch_joint" axis="0 1 0" range="-3.0892 2.6704"/>
              <geom name="right_shoulder_pitch_link" class="right_arm" type="capsule" size="0.03"
                fromto="-0.01 -0.04 -0.01 0.01 -0.04 -0.01"/>
              <body name="right_shoulder_roll_link" pos="0 -0.038 -0.013831" quat="0.990268 0.139172 0 0">
                <inertial pos="-0.000227 -0.00727 -0.063243" quat="0.712604 -0.00710317 -0.0196223 0.701256"
                  mass="0.643" diaginertia="0.000691311 0.000618011 0.000388977"/>
                <joint name="right_shoulder_roll_joint" axis="1 0 0" range="-2.2515 1.5882"/>
                <geom name="right_shoulder_roll_link" class="right_arm" type="capsule" size="0.03"
                  fromto="-0.004 -0.006 -0.038 0 -0.00624 -0.1032"/>
                <body name="right_shoulder_yaw_link" pos="0 -0.00624 -0.1032">
                  <inertial pos="0.010773 0.002949 -0.072009" quat="0.687134 -0.0679942 -0.0964829 0.716879"
                    mass="0.734" diaginertia="0.00106187 0.00103217 0.000400661"/>
                  <joint name="right_shoulder_yaw_joint" axis="0 0 1" range="-2.618 2.618"/>
                  <geom name="right_shoulder_yaw_link" class="right_arm" type="capsule" size="0.03"
                    fromto="0 0 0 0.015783 0 -0.080518"/>
                  <body name="right_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 -0.004454 -0.010062" quat="0.388129 0.388821 0.636132 0.541765" mass="0.6"
                      diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="right_elbow_joint" axis="0 1 0" range="-1.0472 2.0944"/>
                    <geom name="right_elbow_link" class="right_arm" type="capsule" size="0.028"
                      fromto="0 0 0 0.1 -0.00188791 -0.01"/>
                    <body name="right_wrist_roll_link" pos="0.1 -0.00188791 -0.01">
                      <inertial pos="0.0171394 -0.000537591 4.8864e-07" quat="0.411667 0.575338 -0.411094 0.574906"
                        mass="0.085445" diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="right_wrist_roll_joint" axis="1 0 0" range="-1.97222 1.97222"/>
                      <geom name="right_wrist_roll_link" class="right_arm" type="capsule" size="0.026" fromto="0 0 0 0.038 0 0"/>
                      <!-- the wrist centre: the position of right_wrist_pitch_joint -->
                      <site name="right_tracker" class="tracker" pos="0.038 0 0"/>
                      <body name="right_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 0.00111685 -0.00111658" quat="0.643608 0.293036 0.661363 0.249998"
                          mass="0.48405" diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="right_wrist_pitch_joint" axis="0 1 0" range="-1.61443 1.61443"/>
                        <geom name="right_wrist_pitch_link" class="right_arm" type="capsule" size="0.026" fromto="0 0 0 0.046 0 0"/>
                        <body name="right_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0885506 -0.00212216 -0.000374562" quat="0.505358 0.513241 0.493844 0.487149"
                            mass="0.457415" diaginertia="0.00105989 0.000895419 0.000323842"/>
                          <joint name="right_wrist_yaw_joint" axis="0 0 1" range="-1.61443 1.61443"/>
                          <geom name="right_wrist_yaw_link" class="right_arm" type="capsule" size="0.025" fromto="0 0 0 0.035 0 0"/>
                          <!-- Dex3-1 palm (Menagerie's right_hand_palm_link mesh sits at 0.0415 -0.003 0); palm face at +y -->
                          <geom name="right_palm" class="right_hand" type="box" pos="0.0815 -0.003 0" size="0.041 0.018 0.04"/>
                          <site name="right_palm_touch" class="touch" type="box" pos="0.0815 0.015 0" size="0.041 0.006 0.04"/>
                          <!-- where a grasped object's centre sits (the grasp scenario, docs/arm_chains.md): 6 cm in front
                               of the palm face, between the thumb and the fingers' bases, a fingertip grasp. Chosen by a
                               scan of `ulna run --scenario grasp`: every point with x in 0.10..0.12 and y in 0.06..0.08
                               lifted the 5 cm cube 0.09-0.11 m and held it 4.5-4.9 s; nearer the palm (y 0.055) or
                               further out along the fingers (x 0.15) it slipped. -->
                          <site name="right_grasp" class="tracker" pos="0.10 0.075 0"/>
                          <body name="right_hand_thumb_0_link" pos="0.067 -0.003 0">
                            <inertial pos="-0.000884246 0.00863407 0.000944293"
                              quat="0.643965 0.462991 -0.398986 0.460173" mass="0.0862366"
                              diaginertia="1.6546e-05 1.60058e-05 1.43741e-05"/>
                            <joint name="right_hand_thumb_0_joint" axis="0 1 0" range="-1.0472 1.0472"/>
                            <geom name="right_hand_thumb_0_link" class="right_hand" type="capsule" size="0.012"
                              fromto="0 0 0 -0.0025 0.0193 0"/>
                            <body name="right_hand_thumb_1_link" pos="-0.0025 0.0193 0">
                              <inertial pos="-0.000827888 0.0354744 -0.0003809"
                                quat="0.705471 0.685598 -0.0956069 0.15207" mass="0.0588507"
                                diaginertia="1.28514e-05 1.22902e-05 5.9666e-06"/>
                              <joint name="right_hand_thumb_1_joint" axis="0 0 1" range="-1.0472 0.724312"/>
                              <!-- Menagerie's own collision box for this link -->
                              <geom name="right_hand_thumb_1_link" class="right_hand" type="box" size="0.01 0.015 0.01"
                                pos="-0.001 0.032 0"/>
                              <body name="right_hand_thumb_2_link" pos="0 0.0458 0">
                                <inertial pos="-0.00171735 0.0262819 0.000107789"
                                  quat="0.710977 0.703174 0.00766553 0.00017564" mass="0.0203063"
                                  diaginertia="4.61314e-06 3.86645e-06 1.53495e-06"/>
                                <joint name="right_hand_thumb_2_joint" axis="0 0 1" range="-1.74533 0"/>
                                <geom name="right_hand_thumb_2_link" class="right_hand" type="capsule" size="0.009"
                                  fromto="0 0 0 -0.0025 0.042 0"/>
                                <site name="right_thumb_touch" class="touch" type="ellipsoid" pos="-0.0015 0.03 0"
                                  size="0.012 0.022 0.012"/>
                              </body>
                            </body>
                          </body>
                          <body name="right_hand_middle_0_link" pos="0.1192 -0.0046 -0.0285">
                            <inertial pos="0.0354744 -0.000827888 0.0003809" quat="0.606373 0.417187 0.552395 0.391313"
                              mass="0.0588507" diaginertia="1.28514e-05 1.22902e-05 5.9666e-06"/>
                            <joint name="right_hand_middle_0_joint" axis="0 0 1" range="0 1.5708"/>
                            <geom name="right_hand_middle_0_link" class="right_hand" type="capsule" size="0.01"
                              fromto="0 0 0 0.0458 0 0"/>
                            <body name="right_hand_middle_1_link" pos="0.0458 0 0">
                              <inertial pos="0.0262819 -0.00171735 -0.000107789"
                                quat="0.502861 0.502639 0.491799 0.502612" mass="0.0203063"
                                diaginertia="4.61314e-06 3.86645e-06 1.53495e-06"/>
                              <joint name="right_hand_middle_1_joint" axis="0 0 1" range="0 1.74533"/>
                              <geom name="right_hand_middle_1_link" class="right_hand" type="capsule" size="0.009"
                                fromto="0 0 0 0.042 0 0"/>
                              <site name="right_middle_touch" class="touch" type="ellipsoid" pos="0.03 0 0"
                                size="0.022 0.012 0.012"/>
                            </body>
                          </body>
                          <body name="right_hand_index_0_link" pos="0.1192 -0.0046 0.0285">
                            <inertial pos="0.0354744 -0.000827888 0.0003809" quat="0.606373 0.417187 0.552395 0.391313"
                              mass="0.0588507" diaginertia="1.28514e-05 1.22902e-05 5.9666e-06"/>
                            <joint name="right_hand_index_0_joint" axis="0 0 1" range="0 1.5708"/>
                            <geom name="right_hand_index_0_link" class="right_hand" type="capsule" size="0.01"
                              fromto="0 0 0 0.0458 0 0"/>
                            <body name="right_hand_index_1_link" pos="0.0458 0 0">
                              <inertial pos="0.0262819 -0.00171735 -0.000107789"
                                quat="0.502861 0.502639 0.491799 0.502612" mass="0.0203063"
                                diaginertia="4.61314e-06 3.86645e-06 1.53495e-06"/>
                              <joint name="right_hand_index_1_joint" axis="0 0 1" range="0 1.74533"/>
                              <geom name="right_hand_index_1_link" class="right_hand" type="capsule" size="0.009"
                                fromto="0 0 0 0.042 0 0"/>
                              <site name="right_index_touch" class="touch" type="ellipsoid" pos="0.03 0 0"
                                size="0.022 0.012 0.012"/>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Torque motors, one per kept joint, in Menagerie's actuator order; ctrlrange = the joint's actuatorfrcrange
         in Menagerie (N m). Menagerie's position actuators are not used. -->
    <motor name="left_shoulder_pitch_joint" joint="left_shoulder_pitch_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="left_shoulder_roll_joint" joint="left_shoulder_roll_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="left_shoulder_yaw_joint" joint="left_shoulder_yaw_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="left_elbow_joint" joint="left_elbow_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="left_wrist_roll_joint" joint="left_wrist_roll_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="left_wrist_pitch_joint" joint="left_wrist_pitch_joint" ctrllimited="true" ctrlrange="-5 5"/>
    <motor name="left_wrist_yaw_joint" joint="left_wrist_yaw_joint" ctrllimited="true" ctrlrange="-5 5"/>
    <motor name="left_hand_thumb_0_joint" joint="left_hand_thumb_0_joint" ctrllimited="true" ctrlrange="-2.45 2.45"/>
    <motor name="left_hand_thumb_1_joint" joint="left_hand_thumb_1_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="left_hand_thumb_2_joint" joint="left_hand_thumb_2_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="left_hand_middle_0_joint" joint="left_hand_middle_0_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="left_hand_middle_1_joint" joint="left_hand_middle_1_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="left_hand_index_0_joint" joint="left_hand_index_0_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="left_hand_index_1_joint" joint="left_hand_index_1_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>

    <motor name="right_shoulder_pitch_joint" joint="right_shoulder_pitch_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="right_shoulder_roll_joint" joint="right_shoulder_roll_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="right_shoulder_yaw_joint" joint="right_shoulder_yaw_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="right_elbow_joint" joint="right_elbow_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="right_wrist_roll_joint" joint="right_wrist_roll_joint" ctrllimited="true" ctrlrange="-25 25"/>
    <motor name="right_wrist_pitch_joint" joint="right_wrist_pitch_joint" ctrllimited="true" ctrlrange="-5 5"/>
    <motor name="right_wrist_yaw_joint" joint="right_wrist_yaw_joint" ctrllimited="true" ctrlrange="-5 5"/>
    <motor name="right_hand_thumb_0_joint" joint="right_hand_thumb_0_joint" ctrllimited="true" ctrlrange="-2.45 2.45"/>
    <motor name="right_hand_thumb_1_joint" joint="right_hand_thumb_1_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="right_hand_thumb_2_joint" joint="right_hand_thumb_2_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="right_hand_index_0_joint" joint="right_hand_index_0_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="right_hand_index_1_joint" joint="right_hand_index_1_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="right_hand_middle_0_joint" joint="right_hand_middle_0_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
    <motor name="right_hand_middle_1_joint" joint="right_hand_middle_1_joint" ctrllimited="true" ctrlrange="-1.4 1.4"/>
  </actuator>

  <sensor>
    <!-- added for ulna: normal force on each fingertip and palm -->
    <touch name="right_thumb_touch" site="right_thumb_touch"/>
    <touch name="right_index_touch" site="right_index_touch"/>
    <touch name="right_middle_touch" site="right_middle_touch"/>
    <touch name="right_palm_touch" site="right_palm_touch"/>
    <touch name="left_thumb_touch" site="left_thumb_touch"/>
    <touch name="left_index_touch" site="left_index_touch"/>
    <touch name="left_middle_touch" site="left_middle_touch"/>
    <touch name="left_palm_touch" site="left_palm_touch"/>
    <!-- Menagerie's IMU sensors, unchanged (with the base fixed they read zero rate and gravity) -->
    <gyro name="imu-torso-angular-velocity" site="imu_in_torso" noise="5e-4" cutoff="34.9"/>
    <accelerometer name="imu-torso-linear-acceleration" site="imu_in_torso" noise="1e-2" cutoff="157"/>
    <gyro name="imu-pelvis-angular-velocity" site="imu_in_pelvis" noise="5e-4" cutoff="34.9"/>
    <accelerometer name="imu-pelvis-linear-acceleration" site="imu_in_pelvis" noise="1e-2" cutoff="157"/>
  </sensor>
</mujoco>
