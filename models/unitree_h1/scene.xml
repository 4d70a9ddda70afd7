<!-- scene.xml: a tabletop workspace for the Unitree H1 upper body (h1.xml). Options, visual settings, floor,
     object contact parameters and collision bits follow models/scene.xml. SI units.
     Heights: pelvis 0.98 (Menagerie's "home" keyframe), shoulder roll joints at z = 1.419,
     forearms at q = 0 point forward at z ~ 1.07 and end at x ~ 0.33. -->
<mujoco model="h1_scene">
  <include file="h1.xml"/>

  <!-- elliptic friction cones with a high impedance ratio: MuJoCo's advice for grasping without slip -->
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81" cone="elliptic" impratio="10"/>

  <visual>
    <global offwidth="1280" offheight="960" fovy="45"/>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <map znear="0.01"/>
  </visual>

  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.55 0.57 0.60" rgb2="0.45 0.47 0.50" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
    <material name="table" rgba="0.55 0.40 0.25 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="1.2 -0.8 3.0" dir="-0.4 0.3 -1" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.1" material="floor" contype="1" conaffinity="15"/>

    <!-- Table: where models/scene.xml has it relative to the shoulders, scaled by the arms' reach
         (e1 + e2 = 0.60 m here, 0.55 m there): top at z = 0.98 m (0.44 m below the shoulders),
         front edge at x = 0.27 m. -->
    <body name="table" pos="0.57 0 0">
      <geom name="table" type="box" pos="0 0 0.96" size="0.30 0.55 0.02" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_fr" type="box" pos="0.26 -0.50 0.47" size="0.02 0.02 0.47" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_fl" type="box" pos="0.26 0.50 0.47" size="0.02 0.02 0.47" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_br" type="box" pos="-0.26 -0.50 0.47" size="0.02 0.02 0.47" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_bl" type="box" pos="-0.26 0.50 0.47" size="0.02 0.02 0.47" material="table" contype="1" conaffinity="15"/>
    </body>

    <!-- Graspable objects on the table: the cube before the right arm (0.49 m from the right shoulder),
         the cylinder before the left arm (both within the 0.59 m shoulder-to-wrist reach). -->
    <body name="cube" pos="0.45 -0.21 1.005">
      <freejoint name="cube"/>
      <geom name="cube" type="box" size="0.025 0.025 0.025" mass="0.10" rgba="0.85 0.25 0.20 1"
            friction="1.0 0.02 0.001" condim="4" contype="1" conaffinity="15"/>
    </body>
    <body name="cylinder" pos="0.45 0.21 1.03">
      <freejoint name="cylinder"/>
      <geom name="cylinder" type="cylinder" size="0.03 0.05" mass="0.15" rgba="0.20 0.45 0.85 1"
            friction="1.0 0.02 0.001" condim="4" contype="1" conaffinity="15"/>
    </body>

    <!-- A close view of the workspace in front of the right arm. -->
    <camera name="workspace" pos="0.95 -0.75 1.45" xyaxes="0.763 0.646 0 -0.182 0.215 0.959" fovy="50"/>
    <!-- A third-person view of the robot and the table: in front, to the robot's right. -->
    <camera name="overview" pos="2.1 -1.3 2.1" xyaxes="0.596 0.803 0 -0.321 0.238 0.917" fovy="45"/>
  </worldbody>
</mujoco>
