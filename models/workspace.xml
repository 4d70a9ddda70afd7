<!-- workspace.xml: ulna's default workspace (the floor, the table and its objects, the light and the
     views), for a scene to include beside its robot: scene.xml (ulna_robot.xml), scene_neck.xml
     (ulna_robot_neck.xml). SI units. -->
<mujoco model="ulna_workspace">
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

    <!-- Table: top surface at z = 0.90 m, front edge 0.25 m in front of the torso centre. -->
    <body name="table" pos="0.55 0 0">
      <geom name="table" type="box" pos="0 0 0.88" size="0.30 0.55 0.02" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_fr" type="box" pos="0.26 -0.50 0.43" size="0.02 0.02 0.43" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_fl" type="box" pos="0.26 0.50 0.43" size="0.02 0.02 0.43" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_br" type="box" pos="-0.26 -0.50 0.43" size="0.02 0.02 0.43" material="table" contype="1" conaffinity="15"/>
      <geom name="table_leg_bl" type="box" pos="-0.26 0.50 0.43" size="0.02 0.02 0.43" material="table" contype="1" conaffinity="15"/>
    </body>

    <!-- Graspable objects on the table. -->
    <body name="cube" pos="0.38 -0.24 0.925">
      <freejoint name="cube"/>
      <geom name="cube" type="box" size="0.025 0.025 0.025" mass="0.10" rgba="0.85 0.25 0.20 1"
            friction="1.0 0.02 0.001" condim="4" contype="1" conaffinity="15"/>
    </body>
    <body name="cylinder" pos="0.50 0.30 0.95">
      <freejoint name="cylinder"/>
      <geom name="cylinder" type="cylinder" size="0.03 0.05" mass="0.15" rgba="0.20 0.45 0.85 1"
            friction="1.0 0.02 0.001" condim="4" contype="1" conaffinity="15"/>
    </body>

    <!-- A third-person view for snapshots and the viewer: in front, to the robot's right. -->
    <!-- A close view of the workspace in front of the right hand. -->
    <camera name="workspace" pos="0.75 -0.55 1.1" xyaxes="0.663 0.748 0 -0.294 0.261 0.919" fovy="50"/>
    <camera name="overview" pos="1.75 -1.05 1.75" xyaxes="0.574 0.819 0 -0.292 0.205 0.934" fovy="45"/>
  </worldbody>
</mujoco>
