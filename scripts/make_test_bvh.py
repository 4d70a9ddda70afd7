#!/usr/bin/env python3
"""Writes data/bvh/test_arms.bvh: a small BVH file of ulna's own (not captured), with the bone
names and units of the CMU motion-capture skeleton (BVH conversions: about 0.056 m per unit),
Y up, the character facing +Z. Both arms move from a T-pose through reaches, elbow bends and
forearm twists while the chest leans and turns, for testing `ulna import-bvh`.

    python3 scripts/make_test_bvh.py > data/bvh/test_arms.bvh
"""
import math

FPS = 120
FRAMES = 360
ROT = "Zrotation Xrotation Yrotation"


def joint(indent, kind, name, offset, channels, body):
    pad = "  " * indent
    out = [f"{pad}{kind} {name}", f"{pad}{{", f"{pad}  OFFSET {offset[0]:.4f} {offset[1]:.4f} {offset[2]:.4f}",
           f"{pad}  CHANNELS {len(channels.split())} {channels}"]
    out += body
    out.append(f"{pad}}}")
    return out


def end_site(indent, offset):
    pad = "  " * indent
    return [f"{pad}End Site", f"{pad}{{", f"{pad}  OFFSET {offset[0]:.4f} {offset[1]:.4f} {offset[2]:.4f}", f"{pad}}}"]


def arm(indent, side):
    s = -1.0 if side == "Right" else 1.0  # BVH +X is the character's left
    return joint(indent, "JOINT", f"{side}Shoulder", (s * 1.0, 1.6, 0.0), ROT,
                 joint(indent + 1, "JOINT", f"{side}Arm", (s * 2.6, 0.0, 0.0), ROT,
                       joint(indent + 2, "JOINT", f"{side}ForeArm", (s * 5.3, 0.0, 0.0), ROT,
                             joint(indent + 3, "JOINT", f"{side}Hand", (s * 4.4, 0.0, 0.0), ROT,
                                   end_site(indent + 4, (s * 1.2, 0.0, 0.0))))))


lines = ["HIERARCHY"]
lines += joint(0, "ROOT", "Hips", (0, 0, 0), "Xposition Yposition Zposition " + ROT,
               joint(1, "JOINT", "LowerBack", (0, 2.0, 0), ROT,
                     joint(2, "JOINT", "Spine", (0, 2.0, 0), ROT,
                           joint(3, "JOINT", "Spine1", (0, 2.0, 0), ROT, arm(4, "Right") + arm(4, "Left")))))
lines += ["MOTION", f"Frames: {FRAMES}", f"Frame Time: {1.0 / FPS:.6f}"]
for k in range(FRAMES):
    t = k / FPS
    w = 2 * math.pi * t / 3.0
    row = [0.0, 17.0, 0.0, 0.0, 5 * math.sin(w), 0.0]        # Hips: position, rotation
    row += [0.0, 4 * math.sin(0.5 * w), 0.0]                   # LowerBack: lean forward and back
    row += [0.0, 0.0, 8 * math.sin(w)]                         # Spine: turn
    row += [3 * math.sin(0.7 * w), 0.0, 0.0]                   # Spine1: lean sideways
    for side, s in (("Right", -1.0), ("Left", 1.0)):
        row += [0.0, 0.0, 0.0]                                 # Shoulder
        # Arm: from the T-pose down toward the body and forward, varying
        row += [s * (-55 - 20 * math.sin(w)), 10 * math.sin(0.5 * w), s * (-40 - 25 * math.sin(0.8 * w))]
        # ForeArm: elbow bend (about the bone's Y) and a twist (about its X, the bone axis)
        row += [0.0, 40 * math.sin(0.6 * w + s), s * (-60 - 35 * (1 + math.sin(w)))]
        row += [0.0, 0.0, 0.0]                                 # Hand
    lines.append(" ".join(f"{v:.4f}" for v in row))
print("\n".join(lines))
