<!-- scene_neck_no_table.xml: ulna's robot with a neck (models/ulna_robot_neck.xml) over the floor,
     with no table and no objects: the headset's browser test (web/test/xr.test.mjs), whose scripted
     operator calibrates with the arms hanging and then reaches forward. In models/scene_neck.xml
     that motion drives the robot's hands into the table's top from above (the robot starts in
     its ready pose, the hands over the table) and MuJoCo's contact holds them there: the scene
     is not avoided (docs/teleoperation.md, "What avoidance does not do"). The options, the
     lights and the views are models/workspace.xml's. SI units. -->
<mujoco model="ulna_scene_neck_no_table">
  <include file="../../models/ulna_robot_neck.xml"/>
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
  </asset>
  <worldbody>
    <light name="key" pos="1.2 -0.8 2.6" dir="-0.4 0.3 -1" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.1" material="floor" contype="1" conaffinity="15"/>
    <camera name="workspace" pos="0.75 -0.55 1.1" xyaxes="0.663 0.748 0 -0.294 0.261 0.919" fovy="50"/>
    <camera name="overview" pos="1.75 -1.05 1.75" xyaxes="0.574 0.819 0 -0.292 0.205 0.934" fovy="45"/>
  </worldbody>
</mujoco>
