#!/usr/bin/env python3
"""Writes models/nextage.xml: the NEXTAGE OPEN upper body with a Robotiq 2F-140 on each flange.

The two arms and the two grippers are mirror images that differ only in names, signs and limits,
so they are written from one template here instead of by hand. Edit this script, not the XML:

    python3 models/make_robot.py        # rewrites models/nextage.xml

Kinematics, limits and masses follow ../shared/reference/nextage-cell.md (the NEXTAGE OPEN URDF,
tork-a/rtmros_nextage e605274c); units m, rad, kg.
"""
import math
import os

C75 = math.cos(math.radians(7.5))
S75 = math.sin(math.radians(7.5))


def box_inertia(m, sx, sy, sz):
    """Diagonal inertia of a solid box with full sizes sx, sy, sz."""
    return (m * (sy * sy + sz * sz) / 12, m * (sx * sx + sz * sz) / 12, m * (sx * sx + sy * sy) / 12)


def cyl_inertia(m, r, h, axis):
    """Diagonal inertia of a solid cylinder of radius r and length h along axis 0/1/2."""
    a = m * r * r / 2
    b = m * (3 * r * r + h * h) / 12
    return tuple(a if i == axis else b for i in range(3))


def fmt(v):
    return " ".join(f"{x:.6g}" for x in v)


def inertial(pos, mass, diag):
    return f'<inertial pos="{fmt(pos)}" mass="{mass:.6g}" diaginertia="{fmt(diag)}"/>'


# Arm joint table: name suffix, axis, range (left arm), parent offset (left arm, y mirrored).
def arm(side):
    s = 1 if side == "LARM" else -1
    q0 = f"{C75:.12f} {-s * S75:.12f} 0 0"
    j3 = "-1.8326 2.87979" if s > 0 else "-2.87979 1.8326"
    n = side
    return f"""
      <!-- {n}: shoulder yaw; the only joint origin with a rotation (rpy x = {-s}*15 deg) -->
      <body name="{n}_JOINT0_Link" pos="0 {s * 0.145:g} 0.370296" quat="{q0}">
        {inertial((0, 0, 0), 1.326, cyl_inertia(1.326, 0.045, 0.12, 2))}
        <joint name="{n}_JOINT0" class="arm" axis="0 0 1" range="-1.53589 1.53589"/>
        <geom class="robot_link" type="capsule" fromto="0 0 -0.045 0 0 0.045" size="0.045"/>
        <geom class="robot_link" type="capsule" fromto="0 0 0 0 {s * 0.06:g} 0" size="0.04"/>
        <body name="{n}_JOINT1_Link">
          {inertial((-0.02, s * 0.11, -0.125), 1.149, cyl_inertia(1.149, 0.055, 0.25, 2))}
          <joint name="{n}_JOINT1" class="arm" axis="0 1 0" range="-2.44346 1.0472"/>
          <geom class="robot_link" type="capsule" fromto="-0.02 {s * 0.11:g} 0 -0.02 {s * 0.11:g} -0.25" size="0.055"/>
          <body name="{n}_JOINT2_Link" pos="0 {s * 0.095:g} -0.25">
            {inertial((-0.017, s * 0.02, -0.06), 0.578, cyl_inertia(0.578, 0.05, 0.12, 2))}
            <joint name="{n}_JOINT2" class="arm" axis="0 1 0" range="-2.75762 0"/>
            <geom class="robot_link" type="capsule" fromto="-0.017 {s * 0.02:g} 0 -0.017 {s * 0.02:g} -0.12" size="0.05"/>
            <body name="{n}_JOINT3_Link" pos="-0.03 0 0">
              {inertial((0, s * 0.013, -0.18), 0.457, cyl_inertia(0.457, 0.04, 0.115, 2))}
              <joint name="{n}_JOINT3" class="arm" axis="0 0 1" range="{j3}"/>
              <geom class="robot_link" type="capsule" fromto="0 {s * 0.013:g} -0.12 0 {s * 0.013:g} -0.235" size="0.04"/>
              <body name="{n}_JOINT4_Link" pos="0 0 -0.235">
                {inertial((0, 0, -0.045), 0.418, cyl_inertia(0.418, 0.04, 0.09, 2))}
                <joint name="{n}_JOINT4" class="arm" axis="0 1 0" range="-1.74533 1.74533"/>
                <geom class="robot_link" type="capsule" fromto="0 0 0 0 0 -0.09" size="0.04"/>
                <geom class="robot_dark" type="cylinder" fromto="0.01 0 -0.09 0.06 0 -0.09" size="0.035"/>
                <body name="{n}_JOINT5_Link" pos="-0.047 0 -0.09">
                  {inertial((0.019, 0, 0), 1.052, cyl_inertia(1.052, 0.022, 0.038, 0))}
                  <joint name="{n}_JOINT5" class="arm" axis="1 0 0" range="-2.84489 2.84489"/>
                  <geom class="robot_link" type="cylinder" fromto="0 0 0 0.038 0 0" size="0.022"/>
                  <site name="{n}_flange" pos="0 0 0" size="0.005" rgba="1 0 0 1" group="4"/>
{gripper(n)}
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>"""


# Robotiq 2F-140 in its own frame G: z = approach axis, x = closing direction; mounted so that
# G's z is the flange's -x (quat (0.70711, 0, -0.70711, 0) from the reference sheet).
PAD_Z = 0.1945   # pad centre along the approach axis: fingertip 0.2095 minus half the 30 mm pad
HALF_STROKE = 0.07


def finger(n, tag, sx):
    # sx = +1 for finger a (on +x), -1 for finger b; each slides inwards by q in [0, 0.07]
    bar_x = sx * (HALF_STROKE + 0.0075 + 0.006)
    return f"""
                    <body name="{n}_gripper_finger_{tag}">
                      {inertial((sx * 0.08, 0, 0.16), 0.1, box_inertia(0.1, 0.012, 0.03, 0.1))}
                      <joint name="{n}_gripper_finger_{tag}" class="gripper_finger" axis="{-sx} 0 0"/>
                      <geom class="gripper_visual" type="box" pos="{sx * 0.064:g} 0 0.112" size="0.026 0.014 0.005"/>
                      <geom class="gripper_visual" type="box" pos="{bar_x:g} 0 0.1525" size="0.006 0.015 0.0455"/>
                      <geom name="{n}_gripper_pad_{tag}" class="gripper_pad" pos="{sx * (HALF_STROKE + 0.00375):g} 0 {PAD_Z}"/>
                    </body>"""


def gripper(n):
    return f"""                  <body name="{n}_gripper_base" quat="0.707107 0 -0.707107 0">
                    {inertial((0, 0, 0.055), 0.8, box_inertia(0.8, 0.085, 0.075, 0.107))}
                    <geom class="gripper_visual" type="cylinder" pos="0 0 0.007" size="0.0375 0.007"/>
                    <geom class="gripper_housing" type="box" pos="0 0 0.0605" size="0.0425 0.0375 0.0465"/>
                    <site name="{n}_tcp" pos="0 0 {PAD_Z}" size="0.006" rgba="0 1 0 1" group="4"/>{finger(n, "a", 1)}{finger(n, "b", -1)}
                  </body>"""


def gripper_sections(n):
    return {
        "tendon": f"""    <fixed name="{n}_gripper_closure">
      <joint joint="{n}_gripper_finger_a" coef="1"/>
      <joint joint="{n}_gripper_finger_b" coef="1"/>
    </fixed>""",
        "equality": f'    <joint joint1="{n}_gripper_finger_a" joint2="{n}_gripper_finger_b" '
                    f'polycoef="0 1 0 0 0" solref="0.005 1"/>',
        "actuator": f'    <position name="{n}_gripper" class="gripper" tendon="{n}_gripper_closure"/>',
    }


def main():
    arm_joints = [f"{s}_JOINT{i}" for s in ("LARM", "RARM") for i in range(6)]
    body_joints = ["CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1"]
    # force limits (N m): 40 on every joint, so that each servo can hold MoveIt's 1.0 rad/s
    # against the joint damping of 30 N m s/rad (0.8 x 40 / 30 > 1; lower wrist limits made the
    # wrist the slowest joint, about 0.27 rad/s, and tripled the time of a straight approach)
    limits = {0: 40, 1: 40, 2: 40, 3: 40, 4: 40, 5: 40}
    act = []
    for j in body_joints:
        act.append(f'    <position name="{j}" joint="{j}" class="arm" ctrlrange="{jrange(j)}" forcerange="-40 40"/>')
    for j in arm_joints:
        i = int(j[-1])
        act.append(f'    <position name="{j}" joint="{j}" class="arm" ctrlrange="{jrange(j)}" forcerange="-{limits[i]} {limits[i]}"/>')
    g = [gripper_sections(n) for n in ("LARM", "RARM")]
    xml = f"""<!-- GENERATED by models/make_robot.py; edit the script, not this file. -->
<!-- NEXTAGE OPEN (KAWADA) upper body with a Robotiq 2F-140 on each flange. World frame = WAIST
     frame: x forward (towards the worker), y to the robot's left, z up; the floor is at
     z = -0.97. Kinematics, limits and masses: ../shared/reference/nextage-cell.md. -->
<mujocoinclude>
  <worldbody>
    <body name="WAIST" pos="0 0 0">
      <geom class="robot_base" type="box" pos="-0.183 0 -0.37" size="0.295 0.295 0.6"/>
      <body name="CHEST_JOINT0_Link">
        {inertial((-0.051, 0, 0.392), 3.0, box_inertia(3.0, 0.27, 0.44, 0.32))}
        <joint name="CHEST_JOINT0" class="arm" axis="0 0 1" range="-2.84489 2.84489"/>
        <geom class="robot_link" type="box" pos="-0.051 0 0.392" size="0.135 0.22 0.16"/>
        <geom class="robot_dark" type="cylinder" pos="-0.051 0 0.24" size="0.12 0.02"/>
        <body name="HEAD_JOINT0_Link" pos="0 0 0.5695">
          {inertial((0, 0, -0.02), 0.318, cyl_inertia(0.318, 0.04, 0.05, 2))}
          <joint name="HEAD_JOINT0" class="arm" axis="0 0 1" range="-1.22173 1.22173"/>
          <geom class="robot_dark" type="cylinder" pos="0 0 -0.02" size="0.04 0.025"/>
          <body name="HEAD_JOINT1_Link">
            {inertial((-0.035, 0, 0.084), 0.081, box_inertia(0.081, 0.24, 0.22, 0.21))}
            <joint name="HEAD_JOINT1" class="arm" axis="0 1 0" range="-0.349066 1.22173"/>
            <!-- the sheet's 0.24 m deep head box, shortened at the front to x = 0.055 so that
                 the face, the lenses and the box all lie behind the cameras at x = 0.059959 -->
            <geom class="robot_link" type="box" pos="-0.05 0 0.084" size="0.105 0.11 0.105"/>
            <geom class="robot_dark" type="box" pos="0.0535 0 0.095" size="0.002 0.1 0.035"/>
            <geom class="robot_lens" type="cylinder" pos="0.0565 0.069754 0.095" quat="0.707107 0 0.707107 0" size="0.016 0.001"/>
            <geom class="robot_lens" type="cylinder" pos="0.0565 -0.069754 0.095" quat="0.707107 0 0.707107 0" size="0.016 0.001"/>
            <!-- head cameras (VRML): 640 x 480, field of view 0.5777 rad; MuJoCo cameras look
                 along their -z with +y up, so the camera frame is rotated to look along +x -->
            <camera name="head_left" pos="0.059959 0.069754 0.095" xyaxes="0 -1 0 0 0 1" fovy="33.1"/>
            <camera name="head_right" pos="0.059959 -0.069754 0.095" xyaxes="0 -1 0 0 0 1" fovy="33.1"/>
          </body>
        </body>{arm("LARM")}{arm("RARM")}
      </body>
    </body>
  </worldbody>

  <tendon>
{g[0]["tendon"]}
{g[1]["tendon"]}
  </tendon>

  <equality>
{g[0]["equality"]}
{g[1]["equality"]}
  </equality>

  <actuator>
{chr(10).join(act)}
{g[0]["actuator"]}
{g[1]["actuator"]}
  </actuator>
</mujocoinclude>
"""
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "nextage.xml")
    with open(out, "w") as f:
        f.write(xml)


RANGES = {
    "CHEST_JOINT0": "-2.84489 2.84489", "HEAD_JOINT0": "-1.22173 1.22173",
    "HEAD_JOINT1": "-0.349066 1.22173", "JOINT0": "-1.53589 1.53589",
    "JOINT1": "-2.44346 1.0472", "JOINT2": "-2.75762 0", "JOINT4": "-1.74533 1.74533",
    "JOINT5": "-2.84489 2.84489",
}


def jrange(j):
    if j in RANGES:
        return RANGES[j]
    side, jj = j.split("_")
    if jj == "JOINT3":
        return "-1.8326 2.87979" if side == "LARM" else "-2.87979 1.8326"
    return RANGES[jj]


if __name__ == "__main__":
    main()
