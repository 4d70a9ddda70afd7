#!/usr/bin/env python3
"""The layer rules (docs/architecture.md, "The layers"): no include upward.

Each folder of src/ (and include/ulna/, the installed core) may include the project's headers
of the folders listed for it, and nothing else of the project (in quotes or angle brackets). The
core (and the nodes' logic) includes Eigen and the standard headers listed below only: no I/O,
no threads, no third-party library; the loop core (src/teleop/) no DDS, HDF5, Beast or
GStreamer header. An include without a folder is the file's own directory or one of the
generated headers named for its layer. Run from anywhere:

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
    # the processes: every layer wired into one program (apps/ only parses their options)
    "src/programs": CORE | {"nodes", "io", "sim", "teleop", "taps", "viewer", "episode", "dds", "unitree", "replay"},
}
# what the core may include besides its own headers: Eigen and these standard headers (no I/O,
# no threads, no clock)
CORE_STD = set("""algorithm array atomic bit bitset cassert cctype cfloat climits cmath compare complex concepts
    csignal cstddef cstdint cstdio cstdlib cstring deque functional initializer_list iterator limits map memory
    numbers numeric optional random set span stdexcept string string_view tuple type_traits unordered_map utility
    variant vector""".split())
# ... the nodes' logic also the clock's types (it is handed the time, it reads no clock)
NODES_STD = CORE_STD | {"chrono"}
# third-party headers the loop core may not include (the taps' business)
TELEOP_FORBIDDEN = re.compile(r"(fastdds|fastrtps|boost|H5|hdf5|gst|libav|EGL|GL)")
# folder-less headers each layer may include besides its own directory's: generated ones
GENERATED = {
    "src/dds": re.compile(r"ulna_msgs(PubSubTypes)?\.h$"),
    "src/unitree": re.compile(r"unitree_(hg|go|api)(PubSubTypes)?\.h$"),
    "src/teleop": re.compile(r"report_assets\.hpp$"),
    "src/programs": re.compile(r"(ulna_msgs|unitree_(hg|go|api))(PubSubTypes)?\.h$"),
}
PROJECT_FOLDERS = {"ulna", "kinematics", "geometry", "control", "hand", "nodes", "io", "sim", "viewer", "dds",
                   "episode", "unitree", "teleop", "taps", "replay", "programs"}
INCLUDE = re.compile(r'^\s*#\s*include\s+([<"])([^>"]+)[>"]')


def layer_of(path: pathlib.Path) -> str | None:
    rel = path.relative_to(ROOT).as_posix()
    best = None
    for folder in ALLOWED:
        if rel.startswith(folder + "/") and (best is None or len(folder) > len(best)):
            best = folder
    return best


def system_problem(layer: str, name: str) -> str | None:
    """Why a <...> include of a library breaks the layer's rule, or None."""
    folder = name.split("/")[0]
    if layer in ("include/ulna", "src", "src/kinematics", "src/geometry", "src/control", "src/hand", "src/nodes"):
        allowed = NODES_STD if layer == "src/nodes" else CORE_STD
        if folder not in ("Eigen", "unsupported") and name not in allowed:
            return f"{layer} is the core (Eigen and {len(allowed)} standard headers) and includes <{name}>"
    if name.startswith("CLI/") and not layer.startswith("apps"):
        return f"{layer} includes <{name}>: parsing the command line is apps/'s"
    if layer == "src/teleop" and TELEOP_FORBIDDEN.match(name):
        return f"src/teleop is the loop core and includes <{name}> (the taps' or the transport's)"
    return None


def check(path: pathlib.Path, layer: str) -> list[str]:
    own = layer.split("/")[-1]
    allowed = ALLOWED[layer] | {own}
    problems = []
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        m = INCLUDE.match(line)
        if not m:
            continue
        kind, name = m.groups()
        where = f"{path.relative_to(ROOT)}:{number}"
        folder = name.split("/")[0] if "/" in name else None
        if folder in PROJECT_FOLDERS:  # the project's, in quotes or angle brackets
            if folder not in allowed:
                problems.append(f"{where}: {layer} may not include \"{name}\" ({folder}/ is not below it)")
            continue
        if kind == "<":
            why = system_problem(layer, name)
            if why:
                problems.append(f"{where}: {why}")
            continue
        generated = GENERATED.get(layer)
        if folder is None and not (path.parent / name).exists() and not (generated and generated.search(name)):
            problems.append(f"{where}: {layer} includes \"{name}\", neither beside it nor a header generated for it")
        elif folder is not None:
            problems.append(f"{where}: \"{name}\" is in no folder of the project")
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
