<!-- h1.xml: Unitree H1 upper body (fixed pelvis, torso and two 4-DOF arms) for ulna.
     Written from MuJoCo Menagerie's unitree_h1/h1.xml (google-deepmind/mujoco_menagerie, BSD-3-Clause, see
     LICENSE and README.md). Kept bodies, joints and inertials are Menagerie's, unchanged; the legs and the torso
     joint are removed and every mesh is replaced by capsules, boxes and spheres. Include it from a scene.
     Frames: world X forward, Y to the robot's left, Z up; SI units; angles in radians. -->
<mujoco model="h1">
  <compiler angle="radian" autolimits="true"/>

  <statistic meansize="0.05"/>

  <default>
    <default class="h1">
      <joint damping="1" armature="0.1"/>
      <geom group="1" material="body"/>
      <site size="0.001" rgba="0.5 0.5 0.5 0.3" group="4"/>
      <!-- contact bits as in models/ulna_robot.xml: 1 world/objects, 2 right arm, 4 left arm, 8 rest of the robot -->
      <default class="robot"><geom contype="8" conaffinity="15"/></default>
      <default class="right_arm"><geom contype="2" conaffinity="13"/></default>
      <default class="left_arm"><geom contype="4" conaffinity="11"/></default>
      <default class="tracker"><site group="3" size="0.012" rgba="0.2 0.8 0.2 0.5"/></default>
    </default>
  </default>

  <asset>
    <material name="black" rgba="0.1 0.1 0.1 1"/>
    <!-- lighter than Menagerie's black so the robot shows against a dark background; head and helmet stay black -->
    <material name="body" rgba="0.32 0.34 0.38 1"/>
  </asset>

  <worldbody>
    <!-- Fixed base: no freejoint. z = 0.98 is the pelvis height of Menagerie's "home" keyframe
         (unitree_h1/scene.xml: qpos 0 0 0.98, knees bent 0.8 rad), i.e. where the pelvis is when H1 stands. -->
    <body name="pelvis" pos="0 0 0.98" childclass="h1">
      <inertial pos="-0.0002 4e-05 -0.04522" quat="0.498303 0.499454 -0.500496 0.501741" mass="5.39"
        diaginertia="0.0490211 0.0445821 0.00824619"/>
      <geom name="pelvis" class="robot" type="box" pos="-0.01 0 -0.09" size="0.07 0.1 0.05"/>
      <!-- torso_link: Menagerie's hinge "torso" (yaw, range +-2.35) is removed; the torso is rigid at 0. -->
      <body name="torso_link">
        <inertial pos="0.000489 0.002797 0.20484" quat="0.999989 -0.00130808 -0.00282289 -0.00349105" mass="17.789"
          diaginertia="0.487315 0.409628 0.127837"/>
        <!-- Menagerie's own collision primitives for the torso link -->
        <geom name="head" class="robot" material="black" type="capsule" size="0.06" fromto="0.05 0 0.68 0.05 0 0.6"/>
        <geom name="helmet" class="robot" material="black" type="sphere" size="0.073" pos="0.045 0 0.68"/>
        <geom name="torso" class="robot" type="box" size="0.07 0.1 0.22" pos="0 0 0.25"/>
        <geom name="hip" class="robot" type="capsule" size="0.05" fromto="0 -0.1 -0.05 0 0.1 -0.05"/>
        <site name="imu" pos="-0.04452 -0.01891 0.27756"/>
        <!-- stereo head camera: 6.5 cm baseline in front of the face, same orientation as ulna_robot.xml -->
        <camera name="head_left" pos="0.12 0.0325 0.64" xyaxes="0 -1 0 0.766044 0 0.642788" fovy="75"/>
        <camera name="head_right" pos="0.12 -0.0325 0.64" xyaxes="0 -1 0 0.766044 0 0.642788" fovy="75"/>

        <body name="left_shoulder_pitch_link" pos="0.0055 0.15535 0.42999" quat="0.976296 0.216438 0 0">
          <inertial pos="0.005045 0.053657 -0.015715" quat="0.814858 0.579236 -0.0201072 -0.00936488" mass="1.033"
            diaginertia="0.00129936 0.000987113 0.000858198"/>
          <joint name="left_shoulder_pitch" axis="0 1 0" range="-2.87 2.87"/>
          <geom name="left_shoulder_pitch_link" class="left_arm" type="capsule" size="0.04"
            fromto="0 0 0 -0.0055 0.0565 -0.0165"/>
          <body name="left_shoulder_roll_link" pos="-0.0055 0.0565 -0.0165" quat="0.976296 -0.216438 0 0">
            <inertial pos="0.000679 0.00115 -0.094076" quat="0.732491 0.00917179 0.0766656 0.676384" mass="0.793"
              diaginertia="0.00170388 0.00158256 0.00100336"/>
            <joint name="left_shoulder_roll" axis="1 0 0" range="-0.34 3.11"/>
            <geom name="left_shoulder" class="left_arm" type="capsule" size="0.04" fromto="0 0.01 0.008 0 -0.07 -0.02"/>
            <body name="left_shoulder_yaw_link" pos="0 0 -0.1343">
              <inertial pos="0.01365 0.002767 -0.16266" quat="0.703042 -0.0331229 -0.0473362 0.708798" mass="0.839"
                diaginertia="0.00408038 0.00370367 0.000622687"/>
              <joint name="left_shoulder_yaw" axis="0 0 1" range="-1.3 4.45"/>
              <geom name="left_upper_arm" class="left_arm" type="capsule" size="0.03" fromto="0 0 0.15 0 0 -0.2"/>
              <body name="left_elbow_link" pos="0.0185 0 -0.198">
                <inertial pos="0.15908 -0.000144 -0.015776" quat="0.0765232 0.720327 0.0853116 0.684102" mass="0.669"
                  diaginertia="0.00601829 0.00600579 0.000408305"/>
                <joint name="left_elbow" axis="0 1 0" range="-1.25 2.61"/>
                <geom name="left_forearm" class="left_arm" type="capsule" size="0.025" fromto="0 0 0 0.28 0 -0.015"/>
                <geom name="left_forearm_end" class="left_arm" type="sphere" size="0.033" pos="0.28 0 -0.015"/>
                <!-- wrist end of the forearm: the hand mount of Unitree's h1_with_hand URDF (left_hand_joint) -->
                <site name="left_tracker" class="tracker" pos="0.2605 0 -0.0185"/>
              </body>
            </body>
          </body>
        </body>

        <body name="right_shoulder_pitch_link" pos="0.0055 -0.15535 0.42999" quat="0.976296 -0.216438 0 0">
          <inertial pos="0.005045 -0.053657 -0.015715" quat="0.579236 0.814858 0.00936488 0.0201072" mass="1.033"
            diaginertia="0.00129936 0.000987113 0.000858198"/>
          <joint name="right_shoulder_pitch" axis="0 1 0" range="-2.87 2.87"/>
          <geom name="right_shoulder_pitch_link" class="right_arm" type="capsule" size="0.04"
            fromto="0 0 0 -0.0055 -0.0565 -0.0165"/>
          <body name="right_shoulder_roll_link" pos="-0.0055 -0.0565 -0.0165" quat="0.976296 0.216438 0 0">
            <inertial pos="0.000679 -0.00115 -0.094076" quat="0.676384 0.0766656 0.00917179 0.732491" mass="0.793"
              diaginertia="0.00170388 0.00158256 0.00100336"/>
            <joint name="right_shoulder_roll" axis="1 0 0" range="-3.11 0.34"/>
            <geom name="right_shoulder" class="right_arm" type="capsule" size="0.04" fromto="0 -0.01 0.008 0 0.07 -0.02"/>
            <body name="right_shoulder_yaw_link" pos="0 0 -0.1343">
              <inertial pos="0.01365 -0.002767 -0.16266" quat="0.708798 -0.0473362 -0.0331229 0.703042" mass="0.839"
                diaginertia="0.00408038 0.00370367 0.000622687"/>
              <joint name="right_shoulder_yaw" axis="0 0 1" range="-4.45 1.3"/>
              <geom name="right_upper_arm" class="right_arm" type="capsule" size="0.03" fromto="0 0 0.15 0 0 -0.2"/>
              <body name="right_elbow_link" pos="0.0185 0 -0.198">
                <inertial pos="0.15908 0.000144 -0.015776" quat="-0.0765232 0.720327 -0.0853116 0.684102" mass="0.669"
                  diaginertia="0.00601829 0.00600579 0.000408305"/>
                <joint name="right_elbow" axis="0 1 0" range="-1.25 2.61"/>
                <geom name="right_forearm" class="right_arm" type="capsule" size="0.025" fromto="0 0 0 0.28 0 -0.015"/>
                <geom name="right_forearm_end" class="right_arm" type="sphere" size="0.033" pos="0.28 0 -0.015"/>
                <!-- wrist end of the forearm: the hand mount of Unitree's h1_with_hand URDF (right_hand_joint) -->
                <site name="right_tracker" class="tracker" pos="0.2605 0 -0.0185"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- Menagerie's: the shoulder capsules reach into the torso box -->
    <exclude body1="torso_link" body2="left_shoulder_roll_link"/>
    <exclude body1="torso_link" body2="right_shoulder_roll_link"/>
  </contact>

  <actuator>
    <!-- Menagerie's arm motors (torque, N m), unchanged; the leg and torso motors are gone with their joints -->
    <motor class="h1" name="left_shoulder_pitch" joint="left_shoulder_pitch" ctrllimited="true" ctrlrange="-40 40"/>
    <motor class="h1" name="left_shoulder_roll" joint="left_shoulder_roll" ctrllimited="true" ctrlrange="-40 40"/>
    <motor class="h1" name="left_shoulder_yaw" joint="left_shoulder_yaw" ctrllimited="true" ctrlrange="-18 18"/>
    <motor class="h1" name="left_elbow" joint="left_elbow" ctrllimited="true" ctrlrange="-18 18"/>
    <motor class="h1" name="right_shoulder_pitch" joint="right_shoulder_pitch" ctrllimited="true" ctrlrange="-40 40"/>
    <motor class="h1" name="right_shoulder_roll" joint="right_shoulder_roll" ctrllimited="true" ctrlrange="-40 40"/>
    <motor class="h1" name="right_shoulder_yaw" joint="right_shoulder_yaw" ctrllimited="true" ctrlrange="-18 18"/>
    <motor class="h1" name="right_elbow" joint="right_elbow" ctrllimited="true" ctrlrange="-18 18"/>
  </actuator>
</mujoco>
