#!/usr/bin/env python3
"""Writes models/ulna_robot.xml: ulna's dual-arm, five-finger upper body (MJCF, MuJoCo 2.2.2).

The right arm and hand are described once, below; the left ones are their mirror image
across the robot's XZ plane (M = diag(1, -1, 1)): positions p -> M p, joint axes a -> -M a,
frame rotations R -> M R M. That is exactly ulna's kinematic convention (docs/kinematics.md),
so the same joint angles give mirror-image postures and the same limits serve both arms.

The generated files are committed; run this script only to change the robot:
    python3 scripts/gen_robot_model.py > models/ulna_robot.xml
    python3 scripts/gen_robot_model.py --neck > models/ulna_robot_neck.xml
--neck: the same robot with a two-joint neck (yaw, then pitch) carrying the head and its
stereo camera, for the headset's head to aim (docs/xr.md). At zero it is the first robot.
Standard library only.
"""
import math
import sys

# ---------------------------------------------------------------------------------------
# Dimensions [m], masses [kg], limits [rad], torques [N m]
# ---------------------------------------------------------------------------------------
SHOULDER_Y = 0.20          # shoulders 0.40 m apart
SHOULDER_Z = 1.30          # shoulder centres above the floor
UPPER_ARM = 0.30           # e1: shoulder centre -> elbow centre
FOREARM = 0.25             # e2: elbow centre -> wrist centre (the tracker origin)

# name, axis (right arm, in the body frame), range, max torque, damping, armature
ARM_JOINTS = {
    "upper_arm": [
        ("shoulder_pitch", (0, 1, 0), (-3.05, 0.87), 40.0, 0.5, 0.02),
        ("shoulder_roll", (1, 0, 0), (-1.5708, 0.80), 40.0, 0.5, 0.02),
        ("shoulder_yaw", (0, 0, 1), (-1.5708, 1.5708), 20.0, 0.3, 0.01),
    ],
    "forearm": [
        ("elbow", (0, 1, 0), (-2.62, 0.0), 25.0, 0.3, 0.01),
        ("forearm_roll", (0, 0, 1), (-2.8, 1.2), 6.0, 0.05, 0.002),  # 0 = palm down with the forearm forward; supination < 0
    ],
    "hand": [
        ("wrist_pitch", (0, 1, 0), (-1.22, 1.22), 5.0, 0.05, 0.002),
        ("wrist_yaw", (1, 0, 0), (-0.35, 0.52), 5.0, 0.05, 0.002),
    ],
}

# Fingers of the right hand. The palm faces -X, the fingers extend along -Z, the thumb is on
# +Y (toward the body when the arm hangs): with the forearm held forward the palm faces down.
#   name: (MCP position in the hand frame, segment lengths, capsule radius, segment masses)
FINGERS = {
    "index": ((0.0, 0.029, -0.095), (0.043, 0.025, 0.020), 0.0085, (0.012, 0.008, 0.006)),
    "middle": ((0.0, 0.0095, -0.097), (0.046, 0.028, 0.021), 0.0085, (0.012, 0.008, 0.006)),
    "ring": ((0.0, -0.0095, -0.095), (0.043, 0.026, 0.020), 0.0080, (0.012, 0.008, 0.006)),
    "little": ((0.0, -0.028, -0.090), (0.034, 0.019, 0.018), 0.0075, (0.012, 0.008, 0.006)),
}
FINGER_JOINTS = [  # (suffix, axis, range, max torque); the first two act at the MCP
    ("mcp_abduction", (1, 0, 0), (-0.35, 0.35), 0.4),
    ("mcp_flexion", (0, 1, 0), (-0.35, 1.57), 0.8),
    ("pip", (0, 1, 0), (0.0, 1.75), 0.6),
    ("dip", (0, 1, 0), (0.0, 1.40), 0.4),
]
# Thumb: CMC at the back of the palm near the wrist. Open, it points out to the side (+y) and
# a little forward; its flexion axis is local y, so flexion swings the tip toward local -x,
# set toward the palm side: fully flexed (about 80 deg) it points down from the palm's back
# edge, opposing the fingers, which curl down in front: a 5 cm object under the palm is held
# between them.
THUMB_BASE = (-0.012, 0.006, -0.015)
THUMB_DIR = (-0.10, 0.99, 0.0)         # local -z, open
THUMB_OPPOSE = (-0.99, 0.0, -0.10)     # local -x (before orthogonalisation): where flexion goes
THUMB_LENGTHS = (0.040, 0.032, 0.027)
THUMB_RADIUS = 0.0095
THUMB_MASSES = (0.018, 0.010, 0.008)
THUMB_JOINTS = [
    ("cmc_abduction", (1, 0, 0), (-0.30, 1.00), 0.8),
    ("cmc_flexion", (0, 1, 0), (-0.30, 1.55), 0.8),
    ("mcp", (0, 1, 0), (0.0, 1.00), 0.6),
    ("ip", (0, 1, 0), (0.0, 1.30), 0.4),
]
FINGER_DAMPING, FINGER_ARMATURE = 0.005, 0.0005
SEGMENTS = ("proximal", "middle", "distal")

# Contact bits: scene 1, right hand 2, left hand 4, the rest of the robot 8. A hand does not
# collide with itself (palm and fingers), everything else does.
CONTACT = {"right_hand": (2, 1 | 4 | 8), "left_hand": (4, 1 | 2 | 8), "robot": (8, 15)}


# ---------------------------------------------------------------------------------------
# Small vector helpers and the mirror
# ---------------------------------------------------------------------------------------
def norm(v):
    n = math.sqrt(sum(x * x for x in v))
    return tuple(x / n for x in v)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def mirror_p(p, side):
    return p if side == "right" else (p[0], -p[1], p[2])


def mirror_axis(a, side):
    return a if side == "right" else (-a[0], a[1], -a[2])


def quat_from_matrix(R):
    """R as rows; returns (w, x, y, z)."""
    t = R[0][0] + R[1][1] + R[2][2]
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        return (0.25 * s, (R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s)
    i = max(range(3), key=lambda k: R[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + R[i][i] - R[j][j] - R[k][k]) * 2
    q = [0.0] * 4
    q[0] = (R[k][j] - R[j][k]) / s
    q[1 + i] = 0.25 * s
    q[1 + j] = (R[j][i] + R[i][j]) / s
    q[1 + k] = (R[k][i] + R[i][k]) / s
    return tuple(q)


def thumb_quat(side):
    z = norm(tuple(-x for x in THUMB_DIR))
    x0 = norm(tuple(-x for x in THUMB_OPPOSE))
    x = norm(tuple(a - dot(x0, z) * b for a, b in zip(x0, z)))
    y = cross(z, x)
    R = [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]  # columns x, y, z
    if side == "left":  # M R M
        Mv = (1, -1, 1)
        R = [[Mv[r] * R[r][c] * Mv[c] for c in range(3)] for r in range(3)]
    return quat_from_matrix(R)


def f(v):
    return " ".join(f"{x:.6g}" for x in v)


# ---------------------------------------------------------------------------------------
# Emitters
# ---------------------------------------------------------------------------------------
out = []


def emit(indent, text):
    out.append("  " * indent + text)


def joint(indent, side, name, axis, rng, cls):
    emit(indent, f'<joint name="{side}_{name}" class="{cls}" axis="{f(mirror_axis(axis, side))}" '
                 f'range="{rng[0]:.6g} {rng[1]:.6g}"/>')


def chain(indent, side, finger, base, lengths, radius, masses, joints, quat=None):
    """A finger: proximal (two joints at the MCP/CMC), middle, distal (one joint each)."""
    hand_cls = f"{side}_hand"
    for k, seg in enumerate(SEGMENTS):
        name = f"{side}_{finger}_{seg}"
        pos = mirror_p(base, side) if k == 0 else (0, 0, -lengths[k - 1])
        attrs = f' quat="{f(quat)}"' if (k == 0 and quat) else ""
        emit(indent, f'<body name="{name}" pos="{f(pos)}"{attrs}>')
        for jn, axis, rng, _ in (joints[:2] if k == 0 else joints[k + 1:k + 2]):
            joint(indent + 1, side, f"{finger}_{jn}", axis, rng, "finger")
        emit(indent + 1, f'<geom name="{name}" class="{hand_cls}" type="capsule" '
                         f'fromto="0 0 0 0 0 {-lengths[k]:.6g}" size="{radius:.6g}" mass="{masses[k]:.6g}"/>')
        if seg == "distal":
            # the fingertip pad, on the palm side (-x) of the distal segment
            emit(indent + 1, f'<site name="{side}_{finger}_touch" type="ellipsoid" '
                             f'pos="{f(mirror_p((-0.45 * radius, 0, -0.62 * lengths[k]), side))}" '
                             f'size="{f((0.9 * radius, 1.15 * radius, 0.6 * lengths[k] + radius * 0.3))}" rgba="1 0.3 0.3 0.3"/>')
        indent += 1
    for k in reversed(range(3)):
        indent -= 1
        emit(indent, "</body>")


def arm(side):
    sy = -SHOULDER_Y if side == "right" else SHOULDER_Y
    i = 2
    emit(i, f'<!-- {side} arm: the shoulder frame has the base axes; q = 0 hangs straight down -->')
    emit(i, f'<body name="{side}_upper_arm" pos="0 {sy:.6g} {SHOULDER_Z:.6g}">')
    for jn, axis, rng, _, _, _ in ARM_JOINTS["upper_arm"]:
        joint(i + 1, side, jn, axis, rng, jn)
    emit(i + 1, f'<geom name="{side}_upper_arm" class="robot" type="capsule" fromto="0 0 -0.02 0 0 -0.27" '
                f'size="0.045" mass="2.0"/>')
    emit(i + 1, f'<body name="{side}_forearm" pos="0 0 {-UPPER_ARM:.6g}">')
    for jn, axis, rng, _, _, _ in ARM_JOINTS["forearm"]:
        joint(i + 2, side, jn, axis, rng, jn)
    emit(i + 2, f'<geom name="{side}_forearm" class="robot" type="capsule" fromto="0 0 -0.025 0 0 -0.18" '
                f'size="0.036" mass="1.2"/>')
    emit(i + 2, f'<site name="{side}_tracker" pos="0 0 {-FOREARM:.6g}" size="0.012" rgba="0.2 0.8 0.2 0.5"/>')
    emit(i + 2, f'<body name="{side}_hand" pos="0 0 {-FOREARM:.6g}">')
    for jn, axis, rng, _, _, _ in ARM_JOINTS["hand"]:
        joint(i + 3, side, jn, axis, rng, jn)
    emit(i + 3, f'<geom name="{side}_hand" class="{side}_hand" type="box" pos="{f(mirror_p((0, 0.002, -0.052), side))}" '
                f'size="0.014 0.042 0.045" mass="0.36"/>')
    emit(i + 3, f'<site name="{side}_palm_touch" type="box" pos="{f(mirror_p((-0.014, 0.002, -0.055), side))}" '
                f'size="0.006 0.04 0.04" rgba="1 0.3 0.3 0.3"/>')
    chain(i + 3, side, "thumb", THUMB_BASE, THUMB_LENGTHS, THUMB_RADIUS, THUMB_MASSES, THUMB_JOINTS,
          quat=thumb_quat(side))
    for name, (base, lengths, radius, masses) in FINGERS.items():
        chain(i + 3, side, name, base, lengths, radius, masses, FINGER_JOINTS)
    emit(i + 2, "</body>")
    emit(i + 1, "</body>")
    emit(i, "</body>")


# The neck (--neck): yaw about the torso's Z, then pitch about the head's Y (positive: nose
# down), the pitch axis 5 cm below the head's centre. The ranges keep the head's sphere above
# the torso's top (|pitch| < 0.79 rad does) and within a person's neck.
NECK_Z = 1.41              # the neck body's origin (the torso's top is at 1.39)
NECK_JOINTS = [            # name, axis, range, max torque [N m]
    ("neck_yaw", (0, 0, 1), (-1.4, 1.4), 10.0),
    ("neck_pitch", (0, 1, 0), (-0.6, 0.75), 10.0),
]
NECK_DAMPING, NECK_ARMATURE = 0.2, 0.01


def head(neck):
    """The head and its stereo pair (6.5 cm baseline, looking forward and 50 degrees down at
    the table); on a neck of two joints with --neck, the head's centre where it is without."""
    c, s = math.cos(math.radians(50)), math.sin(math.radians(50))
    i = 2
    if neck:
        emit(2, f'<body name="neck" pos="0 0 {NECK_Z:.6g}">')
        jn, axis, rng, _ = NECK_JOINTS[0]
        emit(3, f'<joint name="{jn}" class="neck" axis="{f(axis)}" range="{rng[0]:.6g} {rng[1]:.6g}"/>')
        emit(3, '<geom name="neck" class="robot" type="capsule" fromto="0 0 0 0 0 0.04" size="0.035" mass="0.6" rgba="0.35 0.38 0.45 1"/>')
        emit(3, f'<body name="head" pos="0 0 {1.50 - NECK_Z:.6g}">')
        jn, axis, rng, _ = NECK_JOINTS[1]
        emit(4, f'<joint name="{jn}" class="neck" pos="0 0 -0.05" axis="{f(axis)}" range="{rng[0]:.6g} {rng[1]:.6g}"/>')
        i = 3
    else:
        emit(2, '<body name="head" pos="0 0 1.50">')
    emit(i + 1, '<geom name="head" class="robot" type="sphere" size="0.095" mass="4" rgba="0.35 0.38 0.45 1"/>')
    for name, y in (("head_left", 0.0325), ("head_right", -0.0325)):
        emit(i + 1, f'<camera name="{name}" pos="0.10 {y:.6g} 0.02" xyaxes="0 -1 0 {s:.6g} 0 {c:.6g}" fovy="75"/>')
    emit(i, '</body>')
    if neck:
        emit(2, '</body>')


def main():
    neck = "--neck" in sys.argv[1:]
    name = "ulna_robot_neck" if neck else "ulna_robot"
    emit(0, f'<!-- {name}.xml: GENERATED by scripts/gen_robot_model.py{" --neck" if neck else ""}; edit that, not this. -->')
    emit(0, '<!-- A fixed torso, two human-sized arms with the seed\'s joints (JP2005-46931A; docs/kinematics.md),')
    emit(0, '     two five-finger hands (20 joints each) with touch sensors, a stereo camera on the head' + (',' if neck else '.'))
    if neck:
        emit(0, '     the head on a neck of two joints (yaw, pitch) that the headset aims (docs/xr.md).')
    emit(0, '     Frames: base X forward, Y toward the left shoulder, Z up; SI units. -->')
    emit(0, f'<mujoco model="{name}">')
    emit(1, '<compiler angle="radian" autolimits="true"/>')
    emit(1, '<default>')
    emit(2, '<default class="ulna">')
    emit(3, '<geom rgba="0.82 0.84 0.88 1" group="1"/>')
    emit(3, '<joint limited="true"/>')
    emit(3, '<site group="3"/>')
    for part in ARM_JOINTS.values():
        for jn, _, _, _, damping, armature in part:
            emit(3, f'<default class="{jn}"><joint damping="{damping:.6g}" armature="{armature:.6g}"/></default>')
    emit(3, f'<default class="finger"><joint damping="{FINGER_DAMPING:.6g}" armature="{FINGER_ARMATURE:.6g}"/></default>')
    if neck:
        emit(3, f'<default class="neck"><joint damping="{NECK_DAMPING:.6g}" armature="{NECK_ARMATURE:.6g}"/></default>')
    for cls, (ct, ca) in CONTACT.items():
        extra = ' friction="1.6 0.02 0.001" condim="4" rgba="0.95 0.80 0.70 1"' if "hand" in cls else ""
        emit(3, f'<default class="{cls}"><geom contype="{ct}" conaffinity="{ca}"{extra}/></default>')
    emit(2, '</default>')
    emit(1, '</default>')
    emit(1, '<worldbody>')
    emit(1, '<body name="torso" childclass="ulna">')
    emit(2, '<geom name="torso" class="robot" type="box" pos="0 0 1.17" size="0.10 0.11 0.22" mass="25" rgba="0.35 0.38 0.45 1"/>')
    head(neck)
    arm("right")
    arm("left")
    emit(1, '</body>')
    emit(1, '</worldbody>')
    # Adjacent links MuJoCo does not drop by itself: the upper arm and the torso (MuJoCo keeps
    # parent-child pairs against world-fixed bodies), and the forearm and the thumb's
    # metacarpal, which lies in the palm next to the wrist (the palm, the forearm's child,
    # would meet the forearm first).
    emit(1, '<contact>')
    for side in ("right", "left"):
        emit(2, f'<exclude body1="torso" body2="{side}_upper_arm"/>')
        emit(2, f'<exclude body1="{side}_forearm" body2="{side}_thumb_proximal"/>')
    if neck:  # the neck on the torso (world-fixed: MuJoCo keeps that pair), and the head (the ranges keep it clear anyway)
        emit(2, '<exclude body1="torso" body2="neck"/>')
        emit(2, '<exclude body1="torso" body2="head"/>')
    emit(1, '</contact>')
    emit(1, '<actuator>')
    for side in ("right", "left"):
        for part in ARM_JOINTS.values():
            for jn, _, _, tmax, _, _ in part:
                emit(2, f'<motor name="{side}_{jn}" joint="{side}_{jn}" ctrlrange="{-tmax:.6g} {tmax:.6g}"/>')
        for finger, joints in [("thumb", THUMB_JOINTS)] + [(n, FINGER_JOINTS) for n in FINGERS]:
            for jn, _, _, tmax in joints:
                emit(2, f'<motor name="{side}_{finger}_{jn}" joint="{side}_{finger}_{jn}" '
                        f'ctrlrange="{-tmax:.6g} {tmax:.6g}"/>')
    if neck:
        for jn, _, _, tmax in NECK_JOINTS:
            emit(2, f'<motor name="{jn}" joint="{jn}" ctrlrange="{-tmax:.6g} {tmax:.6g}"/>')
    emit(1, '</actuator>')
    emit(1, '<sensor>')
    for side in ("right", "left"):
        for finger in ["thumb"] + list(FINGERS):
            emit(2, f'<touch name="{side}_{finger}_touch" site="{side}_{finger}_touch"/>')
        emit(2, f'<touch name="{side}_palm_touch" site="{side}_palm_touch"/>')
    emit(1, '</sensor>')
    emit(0, '</mujoco>')
    print("\n".join(out))


if __name__ == "__main__":
    main()
