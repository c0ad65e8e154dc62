<!-- Robotiq 2F-140 adaptive gripper: default classes shared by both grippers (the bodies are
     written into nextage.xml by make_robot.py, one per flange, prefixed LARM_gripper_ and
     RARM_gripper_).

     Simplified model: two parallel fingers on slide joints along the gripper's x (the closing
     direction), coupled by a joint equality and driven through a fixed tendon (the closure,
     q_a + q_b, 0 = open with 140 mm between the pads, 0.14 = pads touching) by one position
     actuator. The real 2F-140's four-bar linkage also moves the pads about 24 mm along the
     approach axis while closing; this model keeps the pads at a fixed depth (TCP 0.1945 m from
     the mounting face, the pad centre).

     Actuator <side>_gripper: ctrl = commanded closure in metres, ctrlrange [0, 0.14]; the gap
     between the pads is 0.14 - closure. Gain kp = 1500 N/m and force limit 100 N: commanding
     0.14 on a 40 mm part (closure 0.10) squeezes it with about 60 N, inside the real gripper's
     10-125 N range. -->
<mujocoinclude>
  <default>
    <default class="gripper">
      <position kp="1500" ctrlrange="0 0.14" forcerange="-100 100"/>
    </default>
    <default class="gripper_finger">
      <joint type="slide" range="0 0.07" damping="20" armature="0.05"/>
    </default>
    <default class="gripper_visual">
      <geom contype="0" conaffinity="0" group="1" rgba="0.12 0.12 0.13 1" density="0"/>
    </default>
    <default class="gripper_housing">
      <geom contype="2" conaffinity="1" group="1" rgba="0.15 0.15 0.16 1" density="0"/>
    </default>
    <!-- friction pads: 7.5 (x) x 70 (y) x 30 (z) mm, rubber; priority so that their friction
         wins over the part's; condim 4 adds torsional friction against the part turning -->
    <default class="gripper_pad">
      <geom type="box" size="0.00375 0.035 0.015" contype="2" conaffinity="1" group="1"
            condim="4" priority="1" friction="1.2 0.02 0.0001" solref="0.004 1"
            solimp="0.95 0.99 0.001" rgba="0.55 0.5 0.45 1" density="0"/>
    </default>
  </default>
</mujocoinclude>
