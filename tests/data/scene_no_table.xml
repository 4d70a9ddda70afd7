<!-- scene_no_table.xml: ulna's robot (models/ulna_robot.xml) over the floor with no table and no
     objects, for avoidance sessions with nothing under the forearms (tests/control/test_avoidance.cpp).
     The options are workspace.xml's. SI units. -->
<mujoco model="ulna_scene_no_table">
  <include file="../../models/ulna_robot.xml"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81" cone="elliptic" impratio="10"/>
  <worldbody>
    <light name="key" pos="1.2 -0.8 2.6" dir="-0.4 0.3 -1" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.1" contype="1" conaffinity="15"/>
  </worldbody>
</mujoco>
