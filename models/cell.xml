<!-- The paper's assembly cell: a NEXTAGE OPEN with two Robotiq 2F-140 grippers behind an
     aluminium-extrusion workbench. World frame = the robot's WAIST frame (x towards the worker,
     y to the robot's left, z up); the floor is at z = -0.97. -->
<mujoco model="nextage_cell">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" impratio="10"/>
  <size nconmax="400" njmax="1200"/>

  <default>
    <default class="arm">
      <joint damping="5" armature="0.1"/>
      <position kp="100"/>
    </default>
    <default class="robot_base">
      <geom contype="2" conaffinity="1" rgba="0.85 0.86 0.88 1" density="0"/>
    </default>
    <default class="robot_link">
      <geom contype="2" conaffinity="1" rgba="0.92 0.93 0.94 1" density="0"/>
    </default>
    <default class="robot_dark">
      <geom contype="0" conaffinity="0" group="1" rgba="0.25 0.27 0.3 1" density="0"/>
    </default>
    <default class="robot_lens">
      <geom contype="0" conaffinity="0" group="1" rgba="0.05 0.05 0.08 1" density="0"/>
    </default>
  </default>
  <include file="robotiq_2f140.xml"/>

  <visual>
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="2048"/>
  </visual>

  <worldbody>
    <light name="ceiling" pos="0.3 0 2.0" dir="0 0 -1" directional="false" castshadow="true" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" pos="0 0 -0.97" size="4 4 0.1" rgba="0.6 0.6 0.6 1"/>
  </worldbody>
  <include file="nextage.xml"/>
</mujoco>
