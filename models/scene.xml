<!-- scene.xml: ulna's default scene: the robot (ulna_robot.xml) in the workspace (workspace.xml).
     Swap either include to change the robot or the workspace. SI units. -->
<mujoco model="ulna_scene">
  <include file="ulna_robot.xml"/>
  <include file="workspace.xml"/>
</mujoco>
