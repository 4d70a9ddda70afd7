<!-- scene.xml: a tabletop workspace for the Unitree G1 upper body with Dex3-1 hands (g1.xml). Options, visual
     settings, floor, object contact parameters and collision bits follow models/scene.xml. SI units.
     Heights: pelvis 0.79 (Menagerie's "stand" keyframe), shoulder roll joints at z = 1.079,
     forearms at q = 0 point forward at z ~ 0.885 and the hands reach x ~ 0.43. -->
<mujoco model="g1_scene">
  <include file="g1.xml"/>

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
    <light name="key" pos="1.2 -0.8 2.6" dir="-0.4 0.3 -1" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.1" material="floor" contype="1" conaffinity="15"/>

    <!-- Table: top at z = 0.795 m (0.29 m below the shoulders), front edge at x = 0.18 m, 0.11 m in front of the
         torso: low enough that the Dex3-1 fingers clear it in the "ready" posture every scenario starts from
         (at 0.835 m they rested on it: 2 060 table-contact steps in `reach`; here 0). -->
    <body name="table" pos="0.48 0 0">
      <geom name="table" type="box" pos="0 0 0.775" size="0.30 0.50 0.02" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_fr" type="box" pos="0.26 -0.45 0.3775" size="0.02 0.02 0.3775" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_fl" type="box" pos="0.26 0.45 0.3775" size="0.02 0.02 0.3775" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_br" type="box" pos="-0.26 -0.45 0.3775" size="0.02 0.02 0.3775" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_bl" type="box" pos="-0.26 0.45 0.3775" size="0.02 0.02 0.3775" material="table" contype="1" conaffinity="15"/>
    </body>

    <!-- Graspable objects on the table, clear of the hands at q = 0: the cube inboard of the right hand's
         fingers and in front of its thumb (0.40 m from the right shoulder), the cylinder likewise at the left hand. -->
    <body name="cube" pos="0.34 -0.09 0.82">
      <freejoint name="cube"/>
      <geom name="cube" type="box" size="0.025 0.025 0.025" mass="0.10" rgba="0.85 0.25 0.20 1"
            friction="1.0 0.02 0.001" condim="4" contype="1" conaffinity="15"/>
    </body>
    <body name="cylinder" pos="0.36 0.09 0.845">
      <freejoint name="cylinder"/>
      <geom name="cylinder" type="cylinder" size="0.03 0.05" mass="0.15" rgba="0.20 0.45 0.85 1"
            friction="1.0 0.02 0.001" condim="4" contype="1" conaffinity="15"/>
    </body>

    <!-- A close view of the workspace in front of the right hand. -->
    <camera name="workspace" pos="0.75 -0.6 1.1" xyaxes="0.768 0.640 0 -0.207 0.248 0.946" fovy="50"/>
    <!-- A third-person view of the robot and the table: in front, to the robot's right. -->
    <camera name="overview" pos="1.75 -1.05 1.65" xyaxes="0.587 0.810 0 -0.313 0.227 0.922" fovy="45"/>
  </worldbody>
</mujoco>
