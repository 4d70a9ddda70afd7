# Draws docs/architecture.svg (the picture is checked in; run this after changing a layer or a stage).
W, H = 1120, 720
out = []
A = out.append
A(f"<svg xmlns='http://www.w3.org/2000/svg' width='{W}' height='{H}' viewBox='0 0 {W} {H}' font-family='sans-serif'>")
A("<defs><marker id='a' markerWidth='10' markerHeight='8' refX='9' refY='4' orient='auto'><path d='M0,0 L10,4 L0,8 z' fill='#333'/></marker></defs>")
A(f"<rect width='{W}' height='{H}' fill='white'/>")
def box(x, y, w, h, title, sub, fill, stroke):
    A(f"<rect x='{x}' y='{y}' width='{w}' height='{h}' rx='8' fill='{fill}' stroke='{stroke}' stroke-width='1.5'/>")
    cx = x + w / 2
    A(f"<text x='{cx}' y='{y + h/2 - 2}' text-anchor='middle' font-size='13' font-weight='bold'>{title}</text>")
    A(f"<text x='{cx}' y='{y + h/2 + 13}' text-anchor='middle' font-size='11' fill='#444'>{sub}</text>")
def arrow(x1, y1, x2, y2):
    A(f"<line x1='{x1}' y1='{y1}' x2='{x2}' y2='{y2}' stroke='#333' stroke-width='1.8' marker-end='url(#a)'/>")
GREY, ORANGE, GREEN, BLUE, DBLUE, RED = (('#f4f4f4', '#888'), ('#fbf1e6', '#c08040'), ('#eef8ee', '#4a9a4a'),
                                          ('#eef4fb', '#4a78b0'), ('#e4eefa', '#2a5890'), ('#fdecec', '#b04040'))
A("<text x='20' y='30' font-size='18' font-weight='bold'>The layers</text>")
layers = [
    ("CLI: options parsed, one call", "apps/ulna/ (functions ≤ 60 lines, files ≤ 250)", GREY),
    ("programs: ulna run's body, every node", "src/programs/ (no CLI11)", GREY),
    ("taps: metrics, recorders, meters, view", "src/taps/, src/episode/ (HDF5), src/replay/", GREEN),
    ("loop core on any Robot&amp;", "src/teleop/ (run_cycles: source, controller, robot, pacer)", GREEN),
    ("simulator: SimRobot, RobotContext", "src/sim/ (MuJoCo, EGL)", GREEN),
    ("transport: viewer server, DDS, Unitree", "src/viewer/, src/dds/, src/unitree/", ORANGE),
    ("readers: bounded, line-numbered", "src/io/", BLUE),
    ("node logic: supervisor, gate, answer", "src/nodes/ (no DDS, no clock)", BLUE),
    ("core: kinematics, geometry, control, hand", "include/ulna/, src/ (Eigen only, no I/O)", DBLUE),
]
y = 50
for title, sub, (fill, stroke) in layers:
    box(20, y, 350, 58, title, sub, fill, stroke)
    y += 70
A("<text x='380' y='130' font-size='11' fill='#555' transform='rotate(90 380 130)'>each includes only those below it (tools/layer_check.py)</text>")
A("<text x='440' y='30' font-size='18' font-weight='bold'>One tracker sample's path</text>")
x, w, h, gap = 440, 300, 44, 14
steps = [
    ("source", "session · scenario · BVH · headset · DDS", ORANGE),
    ("LatestValue slot", "operator_input.hpp (triple buffer)", ORANGE),
    ("1 input_gate", "verdict · counts · jump · stale, every channel", DBLUE),
    ("2 retarget", "One Euro → elbow-first IK", DBLUE),
    ("3 mode_machine", "tracking · holding · safe stop", DBLUE),
    ("4 targets", "predict · hold · glove · limits", DBLUE),
    ("5 shaping", "critically damped, limited", DBLUE),
    ("6 neck", "the head through the same gate, solved", DBLUE),
    ("7 avoidance", "geometric simulator: every pair", DBLUE),
    ("8 torque_laws", "M(q)(kp e + kd ė) + h + g", DBLUE),
    ("Robot::command_torques", "SimRobot · Unitree robot · robot node", ORANGE),
]
y = 50
ys = []
for i, (title, sub, (fill, stroke)) in enumerate(steps):
    box(x, y, w, h, title, sub, fill, stroke)
    ys.append(y)
    if i + 1 < len(steps):
        arrow(x + w / 2, y + h, x + w / 2, y + h + gap)
    y += h + gap
top, bottom = ys[2] - 8, ys[9] + h + 8
A(f"<rect x='{x-12}' y='{top}' width='{w+24}' height='{bottom-top}' rx='10' fill='none' stroke='#2a5890' stroke-dasharray='6 4'/>")
A(f"<text x='{x+w+18}' y='{top+16}' font-size='12' fill='#2a5890'>Controller::step</text>")
A(f"<text x='{x+w+18}' y='{top+32}' font-size='11' fill='#555'>src/control/, one file a stage, in the</text>")
A(f"<text x='{x+w+18}' y='{top+46}' font-size='11' fill='#555'>order of control::Stage (stages.hpp);</text>")
A(f"<text x='{x+w+18}' y='{top+60}' font-size='11' fill='#555'>no allocation, lock, throw or I/O</text>")
bx = 790
box(bx, ys[7] - 6, 280, 56, "interlock_brake", "a lost geometry node: stop on the path", *RED)
arrow(bx, ys[7] + 22, x + w, ys[9] + 10)
box(bx, ys[8] + 16, 280, 56, "fault_hold", "a NaN command: hold, never 0 N m", *RED)
arrow(bx, ys[8] + 44, x + w, ys[9] + 30)
box(bx, ys[10] - 6, 280, 56, "taps: on_cycle, report", "metrics · episode · session · viewer · XR meters", *GREEN)
arrow(x + w, ys[10] + h / 2, bx, ys[10] + 22)
A("</svg>")
open(__import__('os').path.join(__import__('os').path.dirname(__file__), '..', 'docs', 'architecture.svg'), 'w').write('\n'.join(out) + '\n')
