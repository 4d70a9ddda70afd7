<!-- scene_neck.xml: ulna's robot with a neck (ulna_robot_neck.xml: yaw and pitch carrying the head
     and its stereo camera, aimed by the headset's head: docs/xr.md) in the default workspace. -->
<mujoco model="ulna_scene_neck">
  <include file="ulna_robot_neck.xml"/>
  <include file="workspace.xml"/>
</mujoco>
