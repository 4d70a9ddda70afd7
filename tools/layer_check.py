#!/usr/bin/env python3
"""The layer rules (docs/architecture.md, "The layers"): no include upward.

Each folder of src/ (and include/ulna/, the installed core) may include the project's headers
of the folders listed for it, and nothing else of the project; the core also no third-party
header but Eigen. An include without a folder is the file's own directory or a generated
header (fastddsgen's, the report's assets). Run from anywhere:

    tools/layer_check.py          # prints each include that breaks a rule; exit 1 if any
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent

CORE = {"ulna", "kinematics", "geometry", "control", "hand"}
# folder -> the project folders it may include (besides its own)
ALLOWED = {
    "include/ulna": CORE,
    "src": CORE,  # the files at src/'s top: operator, robot info and poses, scenarios
    "src/kinematics": CORE,
    "src/geometry": CORE,
    "src/control": CORE,
    "src/hand": CORE,
    "src/nodes": CORE,
    "src/io": CORE,
    "src/sim": CORE | {"io"},
    "src/viewer": CORE,
    "src/dds": CORE,
    "src/episode": CORE | {"io"},
    "src/unitree": CORE | {"io", "dds"},
    # the loop core: nothing from the viewer, DDS, the episode writer or the taps
    "src/teleop": CORE | {"io", "sim"},
    "src/taps": CORE | {"io", "sim", "teleop", "viewer", "episode"},
    "src/replay": CORE | {"io", "sim", "teleop", "taps", "viewer", "episode"},
}
# third-party headers the core may not include (it is Eigen and the standard library only)
CORE_FORBIDDEN = re.compile(r"<(mujoco|nlohmann|fastdds|fastrtps|boost|spdlog|H5|hdf5|EGL|GL|gst|openssl|CLI)\b")
INCLUDE = re.compile(r'^\s*#\s*include\s+([<"])([^>"]+)[>"]')


def layer_of(path: pathlib.Path) -> str | None:
    rel = path.relative_to(ROOT).as_posix()
    best = None
    for folder in ALLOWED:
        if rel.startswith(folder + "/") and (best is None or len(folder) > len(best)):
            best = folder
    return best


def check(path: pathlib.Path, layer: str) -> list[str]:
    own = layer.split("/")[-1]
    allowed = ALLOWED[layer] | {own}
    core = layer == "include/ulna" or layer.split("/")[-1] in CORE or layer == "src"
    problems = []
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        m = INCLUDE.match(line)
        if not m:
            continue
        kind, name = m.groups()
        where = f"{path.relative_to(ROOT)}:{number}"
        if kind == "<":
            if core and CORE_FORBIDDEN.match("<" + name):
                problems.append(f"{where}: {layer} is the core (Eigen only) and includes <{name}>")
            continue
        folder = name.split("/")[0] if "/" in name else None
        if folder is not None and folder not in allowed:
            problems.append(f"{where}: {layer} may not include \"{name}\" ({folder}/ is not below it)")
    return problems


def main() -> int:
    problems = []
    files = 0
    for path in sorted(list((ROOT / "src").rglob("*")) + list((ROOT / "include").rglob("*"))):
        if path.suffix not in {".cpp", ".hpp", ".h"} or not path.is_file():
            continue
        layer = layer_of(path)
        if layer is None:
            problems.append(f"{path.relative_to(ROOT)}: in no layer of tools/layer_check.py (add its folder)")
            continue
        files += 1
        problems += check(path, layer)
    for p in problems:
        print(p)
    print(f"layer check: {files} files, {len(problems)} includes against the rules", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
