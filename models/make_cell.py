#!/usr/bin/env python3
"""Writes models/cell_objects.xml (bench, workpieces, shelf, tool stand, drivers, cameras, lights)
and models/keyframes.xml (home, fixation, tools).

    python3 models/make_cell.py

The cell layout is "plausible" in the reference sheet's sense (../shared/reference/
nextage-cell.md, section 4): no drawing of the paper's cell exists. World frame = WAIST frame
(x towards the worker, y to the robot's left, z up), floor at z = -0.97.

Keyframe arm angles were chosen first (solved once with models/tools/solve_keyframes.cc, a
damped-least-squares IK on the TCP sites, and pasted below); the extrusions of `fixation` are
placed where forward kinematics puts the TCPs (tests/sim/cell_test.cc checks the pads are on
the 40 mm faces).
"""
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))

# ---------------------------------------------------------------------------- layout constants
BENCH_TOP = -0.19          # 0.78 m above the floor
BENCH_X = (0.18, 0.93)     # front edge (robot side) and back edge (worker side)
BENCH_Y = 0.60             # half width
PROFILE = 0.04             # 40 x 40 extrusion
FLOOR = -0.97

EXTRUSION_X = 0.36                          # both workpieces' axis line
LYING_Y = (0.02, 0.32)                      # the 300 mm piece lies along y
STANDING_Y = 0.0                            # the 200 mm piece stands at the -y end, touching it

STAND_X = 0.48
STAND_TOP = BENCH_TOP + 0.10                # holder plate top: 0.1 m above the bench
SLOT_Y0, SLOT_PITCH = -0.14, -0.07          # slot i at y = SLOT_Y0 + i * SLOT_PITCH
DRIVERS = [  # name, hex bit mm, handle rgba, band rgba
    ("driver_2", 2.0, "0.95 0.95 0.93 1", "0.2 0.2 0.2 1"),     # white, as in the paper
    ("driver_2_5", 2.5, "0.95 0.8 0.1 1", "0.2 0.2 0.2 1"),     # yellow
    ("driver_3", 3.0, "0.15 0.65 0.25 1", "0.95 0.95 0.93 1"),  # green
    ("driver_4", 4.0, "0.12 0.3 0.85 1", "0.95 0.95 0.93 1"),   # blue
    ("driver_5", 5.0, "0.85 0.12 0.1 1", "0.95 0.95 0.93 1"),   # red
    ("driver_6", 6.0, "0.5 0.2 0.7 1", "0.95 0.95 0.93 1"),     # purple
]
DRIVER_MASS = 0.5

SHELF_X, SHELF_Y = 0.47, 0.46               # shelf centre on the bench, robot's left
SHELF_BOARDS = [BENCH_TOP + 0.012, BENCH_TOP + 0.16]   # board tops
BRACKETS = [(0, -0.05), (0, 0.03), (1, -0.05), (1, 0.03)]  # (board, y offset)

# reachable by the right arm with approach +x (models/tools/solve_keyframes.cc), above the stand
HANDOVER = (0.55, -0.05, 0.15)

# ------------------------------------------------------------------------------ keyframe data
DEG = math.pi / 180
HOME_L = [0.6, 0, -100, -15.2, 9.4, -3.2]
HOME_R = [-0.6, 0, -100, 15.2, 9.4, 3.2]
# solved by models/tools/solve_keyframes.cc (rad)
# LARM_tcp at (0.36, 0.17, -0.165), gripper x = -x_W, approach z = -z_W (from above)
FIXATION_L = [0.014711489727, -0.146425569372, -1.423039107838, -0.261773868396,
              -0.005093769376, -0.013865650689]
# RARM_tcp at (0.36, 0.0, -0.05), gripper x = -x_W, approach z = +y_W (from the robot's right)
FIXATION_R = [-0.314082951673, -0.514847907796, -0.639491976566, -1.199761197746,
              0.169016572623, 0.489936853311]
# RARM_tcp at (0.36, -0.315, 0.02), gripper x = +y_W, approach z = +x_W (facing the stand)
TOOLS_R = [-0.463093176606, 0.215559598781, -1.740016263226, -1.663306234295,
           -1.105557798202, 0.365236891370]
HEAD_DOWN = (0, 0, 1.0)     # neck pitch 57 deg down: the head cameras see the work area
GRIP_OPEN = 0.0
GRIP_CLOSED = 0.14


def fmt(v):
    return " ".join(f"{x:.9g}" for x in v)


# ---------------------------------------------------------------------------- geometry helpers
def box(pos, half, cls, name=None, extra=""):
    n = f' name="{name}"' if name else ""
    return f'<geom{n} class="{cls}" type="box" pos="{fmt(pos)}" size="{fmt(half)}"{extra}/>'


def bench():
    g = []
    x0, x1 = BENCH_X
    xc, hx = (x0 + x1) / 2, (x1 - x0) / 2
    top_t = 0.02
    h = PROFILE / 2
    # the board sits inside the top rails, flush with them
    g.append(box((xc, 0, BENCH_TOP - top_t / 2), (hx - 2 * h, BENCH_Y - 2 * h, top_t / 2),
                 "bench_top", "bench_top"))
    rail_z = BENCH_TOP - h
    low_z = FLOOR + 0.12
    leg_h = (rail_z - h - FLOOR) / 2
    for lx in (x0 + h, x1 - h):
        for ly in (-BENCH_Y + h, BENCH_Y - h):
            g.append(box((lx, ly, FLOOR + leg_h), (h, h, leg_h), "frame"))
    for z in (rail_z, low_z):
        for ly in (-BENCH_Y + h, BENCH_Y - h):
            g.append(box((xc, ly, z), (hx - 2 * h, h, h), "frame"))
            g.append(box((xc, ly, z + h + 0.0002), (hx - 2 * h, 0.005, 0.0003), "slot"))
        for lx in (x0 + h, x1 - h):
            g.append(box((lx, 0, z), (h, BENCH_Y, h), "frame"))
            g.append(box((lx, 0, z + h + 0.0002), (0.005, BENCH_Y, 0.0003), "slot"))
    return "\n    ".join(g)


def extrusion(name, length, pos, quat, mass):
    """HFS8-4040: collision box plus visual slot grooves (10 mm) on the four long faces."""
    h, L = PROFILE / 2, length / 2
    v = [f'<geom name="{name}" class="workpiece" type="box" size="{h} {h} {L}" mass="{mass}"/>']
    for sx, sy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        if sx:
            v.append(box((sx * (h + 0.0002), 0, 0), (0.0003, 0.005, L - 0.002), "slot"))
        else:
            v.append(box((0, sy * (h + 0.0002), 0), (0.005, 0.0003, L - 0.002), "slot"))
    for sz in (1, -1):
        v.append(f'<geom class="slot" type="cylinder" pos="0 0 {sz * (L + 0.0002):.6g}" '
                 f'size="0.0035 0.0003"/>')
    body = "\n      ".join(v)
    return f"""<body name="{name}" pos="{fmt(pos)}" quat="{fmt(quat)}">
      <freejoint name="{name}"/>
      {body}
    </body>"""


def bracket(name, pos):
    """Cast L-bracket 40 x 40 x 20 mm, 50 g: a base leg and an upright leg, 4 mm thick."""
    return f"""<body name="{name}" pos="{fmt(pos)}">
      <freejoint name="{name}"/>
      <geom class="bracket" type="box" pos="0 0 0.002" size="0.02 0.01 0.002" mass="0.026"/>
      <geom class="bracket" type="box" pos="0.018 0 0.022" size="0.002 0.01 0.018" mass="0.024"/>
    </body>"""


def shelf():
    g = []
    d, w = 0.08, 0.10       # half depth (x), half width (y)
    top = SHELF_BOARDS[-1] + 0.14
    for sy in (-1, 1):
        g.append(box((SHELF_X, SHELF_Y + sy * (w + 0.006), (BENCH_TOP + top) / 2),
                     (d, 0.006, (top - BENCH_TOP) / 2), "shelf"))
    g.append(box((SHELF_X - d + 0.004, SHELF_Y, (BENCH_TOP + top) / 2),
                 (0.004, w + 0.012, (top - BENCH_TOP) / 2), "shelf"))
    for z in SHELF_BOARDS:
        g.append(box((SHELF_X, SHELF_Y, z - 0.006), (d, w, 0.006), "shelf_board"))
    g.append(box((SHELF_X, SHELF_Y, top + 0.006), (d, w + 0.012, 0.006), "shelf"))
    return f"""<body name="shelf">
      {chr(10).join("      " + x for x in g).strip()}
    </body>"""


def tool_stand():
    """Holder plate with six 12 mm square holes (bits hang through), on two posts. For contact
    economy the plate collides as one solid box (invisible) and the holes are drawn only; the
    drivers' bits are visual, so a driver rests on the plate by its handle."""
    g, sites = [], []
    hole, d = 0.006, 0.04          # half hole, half plate depth (x)
    t = 0.005                      # half plate thickness
    z = STAND_TOP - t
    ys = [SLOT_Y0 + i * SLOT_PITCH for i in range(6)]
    y_hi, y_lo = ys[0] + 0.05, ys[-1] - 0.05
    g.append(box((STAND_X, (y_hi + y_lo) / 2, z), (d, (y_hi - y_lo) / 2, t), "stand_collision",
                 "tool_stand_plate"))
    # drawn plate: front and back strips, separators between the holes and at the two ends
    g.append(box((STAND_X - (d + hole) / 2, (y_hi + y_lo) / 2, z),
                 ((d - hole) / 2, (y_hi - y_lo) / 2, t), "stand_visual"))
    g.append(box((STAND_X + (d + hole) / 2, (y_hi + y_lo) / 2, z),
                 ((d - hole) / 2, (y_hi - y_lo) / 2, t), "stand_visual"))
    edges = [y_hi] + [y for yy in ys for y in (yy + hole, yy - hole)] + [y_lo]
    for a, b in zip(edges[0::2], edges[1::2]):
        g.append(box((STAND_X, (a + b) / 2, z), (hole, (a - b) / 2, t), "stand_visual"))
    # posts and feet
    for y in (y_hi - 0.01, y_lo + 0.01):
        g.append(box((STAND_X, y, (BENCH_TOP + z - t) / 2), (0.01, 0.01, (z - t - BENCH_TOP) / 2),
                     "stand"))
        g.append(box((STAND_X, y, BENCH_TOP + 0.003), (d, 0.02, 0.003), "stand"))
    for i, y in enumerate(ys):
        sites.append(f'<site name="slot_{i}" pos="{STAND_X} {y:.6g} {STAND_TOP}" size="0.004" '
                     f'group="4"/>')
    body = "\n      ".join(g + sites)
    return f"""<body name="tool_stand">
      {body}
    </body>"""


def driver(name, bit_mm, rgba, band, pos):
    """Electric screwdriver: handle (visual cylinder 40 x 200 mm on a 40 mm square collision box),
    a coloured cap and band, and a 1/4" hex bit 50 mm long pointing down (drawn only). 0.5 kg."""
    tip = bit_mm / 2000
    return f"""<body name="{name}" pos="{fmt(pos)}">
      <freejoint name="{name}"/>
      <inertial pos="0 0 0.09" mass="{DRIVER_MASS}" diaginertia="0.0017 0.0017 0.0001"/>
      <geom name="{name}_handle" class="driver_collision" type="box" pos="0 0 0.1" size="0.02 0.02 0.1"/>
      <geom class="driver_visual" type="cylinder" pos="0 0 0.105" size="0.02 0.095" rgba="{rgba}"/>
      <geom class="driver_visual" type="cylinder" pos="0 0 0.005" size="0.014 0.005" rgba="0.3 0.3 0.32 1"/>
      <geom class="driver_visual" type="cylinder" pos="0 0 0.16" size="0.0205 0.012" rgba="{band}"/>
      <geom class="driver_visual" type="cylinder" pos="0 0 0.2" size="0.018 0.004" rgba="{rgba}"/>
      <geom class="bit_visual" type="cylinder" pos="0 0 -0.02" size="0.003175 0.02"/>
      <geom class="bit_visual" type="cylinder" pos="0 0 -0.045" size="{tip:.6g} 0.005"/>
    </body>"""


def lying_pose():
    y = (LYING_Y[0] + LYING_Y[1]) / 2
    return (EXTRUSION_X, y, BENCH_TOP + PROFILE / 2), (0.7071067811865476, -0.7071067811865476, 0, 0)


def standing_pose():
    return (EXTRUSION_X, STANDING_Y, BENCH_TOP + 0.1), (1, 0, 0, 0)


FREE_BODIES = ["extrusion_300", "extrusion_200"] + [f"bracket_{i}" for i in range(len(BRACKETS))] \
    + [d[0] for d in DRIVERS]


def bracket_pos(i):
    board, dy = BRACKETS[i]
    return (SHELF_X + 0.01, SHELF_Y + dy, SHELF_BOARDS[board])


def slot_pos(i):
    return (STAND_X, SLOT_Y0 + i * SLOT_PITCH, STAND_TOP)


def object_poses():
    poses = {"extrusion_300": lying_pose(), "extrusion_200": standing_pose()}
    for i in range(len(BRACKETS)):
        poses[f"bracket_{i}"] = (bracket_pos(i), (1, 0, 0, 0))
    for i, d in enumerate(DRIVERS):
        poses[d[0]] = (slot_pos(i), (1, 0, 0, 0))
    return poses


def webcam():
    pos = (1.75, -0.05, 0.9)
    target = (0.35, -0.05, 0.314)
    f = [t - p for t, p in zip(target, pos)]
    n = math.sqrt(sum(x * x for x in f))
    f = [x / n for x in f]
    up = (0, 0, 1)
    r = (f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0])
    n = math.sqrt(sum(x * x for x in r))
    r = [x / n for x in r]
    u = (r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0])
    return (f'<camera name="webcam" pos="{fmt(pos)}" xyaxes="{fmt(r)} {fmt(u)}" fovy="43.3"/>')


def objects_xml():
    poses = object_poses()
    bodies = [extrusion("extrusion_300", 0.3, *poses["extrusion_300"], 0.51),
              extrusion("extrusion_200", 0.2, *poses["extrusion_200"], 0.34)]
    for i in range(len(BRACKETS)):
        bodies.append(bracket(f"bracket_{i}", poses[f"bracket_{i}"][0]))
    for name, mm, rgba, band in DRIVERS:
        bodies.append(driver(name, mm, rgba, band, poses[name][0]))
    return f"""<!-- GENERATED by models/make_cell.py; edit the script, not this file. -->
<!-- The assembly cell around the robot: an aluminium-extrusion workbench, the two HFS8-4040
     workpieces of the L (extrusion_300 lying, held by the LEFT arm in `fixation`; extrusion_200
     standing against its -y end, held by the RIGHT arm), a bracket shelf, a tool stand with six
     hex drivers, the worker-side webcam and the lights. -->
<mujocoinclude>
  <worldbody>
    <light name="key" pos="1.3 -0.4 2.1" dir="-0.4 0.15 -0.9" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1" castshadow="true"/>
    <light name="fill" pos="0.6 0.8 1.4" dir="-0.2 -0.5 -0.84" diffuse="0.25 0.25 0.25" specular="0 0 0" castshadow="false"/>
    <light name="worker" pos="2.0 0 0.6" dir="-1 0 -0.2" directional="true" diffuse="0.15 0.15 0.15" specular="0 0 0" castshadow="false"/>
    <geom name="wall" type="plane" pos="-1.4 0 0.5" quat="0.707107 0 0.707107 0" size="3 4 0.1" material="wall" contype="0" conaffinity="0" group="1"/>
    {webcam()}
    <site name="handover" pos="{fmt(HANDOVER)}" size="0.01" group="4" rgba="0 0.6 1 1"/>
    {bench()}
    {shelf()}
    {tool_stand()}
    {chr(10).join("    " + b for b in bodies).strip()}
  </worldbody>
</mujocoinclude>
"""


ROBOT_JOINTS = ["CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1"] + \
    [f"LARM_JOINT{i}" for i in range(6)] + ["LARM_gripper_finger_a", "LARM_gripper_finger_b"] + \
    [f"RARM_JOINT{i}" for i in range(6)] + ["RARM_gripper_finger_a", "RARM_gripper_finger_b"]
ACTUATORS = ["CHEST_JOINT0", "HEAD_JOINT0", "HEAD_JOINT1"] + \
    [f"LARM_JOINT{i}" for i in range(6)] + [f"RARM_JOINT{i}" for i in range(6)] + \
    ["LARM_gripper", "RARM_gripper"]


def keyframe(name, left, right, head=(0, 0, 0), grip=(0.0, 0.0), grip_ctrl=(0.0, 0.0),
             poses=None):
    q = dict(zip(ROBOT_JOINTS, [0.0] * len(ROBOT_JOINTS)))
    q["CHEST_JOINT0"], q["HEAD_JOINT0"], q["HEAD_JOINT1"] = head
    for i in range(6):
        q[f"LARM_JOINT{i}"] = left[i]
        q[f"RARM_JOINT{i}"] = right[i]
    for f in "ab":
        q[f"LARM_gripper_finger_{f}"] = grip[0]
        q[f"RARM_gripper_finger_{f}"] = grip[1]
    qpos = [q[j] for j in ROBOT_JOINTS]
    poses = poses or object_poses()
    for b in FREE_BODIES:
        p, r = poses[b]
        qpos += list(p) + list(r)
    ctrl = dict(q)
    ctrl["LARM_gripper"], ctrl["RARM_gripper"] = grip_ctrl
    c = [ctrl[a] for a in ACTUATORS]
    return f'    <key name="{name}"\n         qpos="{fmt(qpos)}"\n         ctrl="{fmt(c)}"/>'


def keyframes_xml():
    home_l = [a * DEG for a in HOME_L]
    home_r = [a * DEG for a in HOME_R]
    keys = [keyframe("home", home_l, home_r)]
    if FIXATION_L:
        # fingers touch the 40 mm faces: each pad moves in by 0.07 - 0.02
        keys.append(keyframe("fixation", FIXATION_L, FIXATION_R, head=HEAD_DOWN, grip=(0.05, 0.05),
                             grip_ctrl=(GRIP_CLOSED, GRIP_CLOSED)))
    if TOOLS_R:
        keys.append(keyframe("tools", home_l, TOOLS_R, head=HEAD_DOWN))
    return f"""<!-- GENERATED by models/make_cell.py; edit the script, not this file. -->
<!-- Keyframes. qpos order: robot joints {", ".join(ROBOT_JOINTS)}; then the free bodies
     {", ".join(FREE_BODIES)} (x y z qw qx qy qz each). ctrl = the joint angles; gripper ctrl is
     the commanded closure in m (0 open, 0.14 closed). -->
<mujocoinclude>
  <keyframe>
{chr(10).join(keys)}
  </keyframe>
</mujocoinclude>
"""


def main():
    with open(os.path.join(HERE, "cell_objects.xml"), "w") as f:
        f.write(objects_xml())
    with open(os.path.join(HERE, "keyframes.xml"), "w") as f:
        f.write(keyframes_xml())


if __name__ == "__main__":
    main()
