#!/usr/bin/python3
"""Two builds of `ulna run` give the same runs: the reports and the episodes.

    tools/run_equivalence.py record BIN DIR    # every run below with BIN, into DIR
    tools/run_equivalence.py compare DIR_A DIR_B

`record` runs, headless, every scenario `ulna run --help` lists on the bundled robot and on
models/unitree_g1/scene.xml (one report each), and three runs with their outputs: an episode
with its images (--record-episode), a session recorded (--record) with the interlock engaged
(--interlock-at), and a looped session file replayed from that recording (--session --loop).
`compare` says where two directories differ: every report field but the wall-clock ones
(WALL_CLOCK below), the exit codes, every episode dataset (values and shapes; the report
stored in it compared as a report) and attribute but its creation date, and the recorded
session file line by line. Paths are compared with each directory's name replaced.
Exit 0: the same; 1: a difference (each printed); 2: a usage error.
h5py: Debian's /usr/bin/python3 has it (docs/episodes.md).
"""
import json
import math
import os
import subprocess
import sys

SCENARIOS = ["reach", "wave", "cross-arms", "clap", "fast-reach", "grasp", "glitch"]
MODELS = {"bundled": None, "g1": "models/unitree_g1/scene.xml"}
# report keys that measure the machine, not the run (anywhere in the report); an episode's
# bytes too: the file holds the report, whose wall-clock numbers print to different lengths
WALL_CLOCK = {"wall_s", "cycle_us", "deadline_misses", "loop_priority", "created", "date", "max_backlog_steps",
              "render_s", "write_s", "bytes"}
EPISODE_ATTR_SKIP = {"created"}


def repo_root():
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def runs():
    """(name, ulna run arguments, outputs beside the report)."""
    out = []
    for mname, model in MODELS.items():
        for s in SCENARIOS:
            args = ["--scenario", s] + (["--model", model] if model else [])
            out.append((f"{mname}-{s}", args, []))
    out.append(("episode-reach", ["--scenario", "reach", "--duration", "2", "--record-episode", "{dir}/episode-reach.h5"],
                ["episode-reach.h5"]))
    out.append(("record-interlock", ["--scenario", "wave", "--record", "{dir}/session.jsonl", "--interlock-at", "1.0"],
                ["session.jsonl"]))
    out.append(("session-loop", ["--session", "{dir}/session.jsonl", "--loop", "--duration", "7"], []))
    return out


def record(binary, d):
    os.makedirs(d, exist_ok=True)
    for name, args, _ in runs():
        argv = [binary, "run", "--headless", "--quiet", "--report", f"{d}/{name}.json"] + [a.format(dir=d) for a in args]
        r = subprocess.run(argv, cwd=repo_root(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        with open(f"{d}/{name}.log", "w") as f:
            f.write(r.stdout)
        print(f"{name}: exit {r.returncode}")
        with open(f"{d}/{name}.exit", "w") as f:
            f.write(str(r.returncode))


def diff_json(a, b, where, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in WALL_CLOCK:
                continue
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'B' if k not in a else 'A'}")
                continue
            if where.endswith("series") and k == "cycle_us":
                continue
            diff_json(a[k], b[k], f"{where}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: {len(a)} items against {len(b)}")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            diff_json(x, y, f"{where}[{i}]", out)
    elif isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return
    elif a != b:
        out.append(f"{where}: {json.dumps(a)[:80]} against {json.dumps(b)[:80]}")


def diff_episode(pa, pb, out):
    import h5py
    import numpy as np
    with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
        names = []
        fa.visit(names.append)
        other = []
        fb.visit(other.append)
        for n in sorted(set(names) ^ set(other)):
            out.append(f"{pa}:{n}: only in one file")
        for n in sorted(set(names) & set(other)):
            xa, xb = fa[n], fb[n]
            if isinstance(xa, h5py.Dataset) and n.endswith("report"):  # the run's report, as JSON
                diff_json(load_report(xa[()], pa), load_report(xb[()], pb), f"{pa}:{n}", out)
            elif isinstance(xa, h5py.Dataset):
                va, vb = xa[()], xb[()]
                if getattr(va, "shape", None) != getattr(vb, "shape", None):
                    out.append(f"{pa}:{n}: shape {va.shape} against {vb.shape}")
                elif isinstance(va, np.ndarray) and va.dtype.kind == "f":
                    if not np.array_equal(va, vb, equal_nan=True):
                        out.append(f"{pa}:{n}: values differ")
                elif not np.array_equal(va, vb):
                    out.append(f"{pa}:{n}: values differ")
            diff_attrs(xa.attrs, xb.attrs, f"{pa}:{n}", out)
        diff_attrs(fa.attrs, fb.attrs, f"{pa}:/", out)


def load_report(text, path):
    """A report, its directory's name made {dir} (the runs' outputs are in different directories)."""
    if isinstance(text, bytes):
        text = text.decode()
    return json.loads(text.replace(os.path.dirname(os.path.abspath(path)), "{dir}"))


def diff_attrs(a, b, where, out):
    for k in sorted(set(a) | set(b)):
        if k in EPISODE_ATTR_SKIP:
            continue
        if k not in a or k not in b:
            out.append(f"{where}@{k}: only in one")
        elif str(a[k]) != str(b[k]):
            out.append(f"{where}@{k}: {str(a[k])[:60]} against {str(b[k])[:60]}")


def compare(da, db):
    out = []
    compared = 0
    for name, _, files in runs():
        for suffix in (".exit",):
            if open(f"{da}/{name}{suffix}").read() != open(f"{db}/{name}{suffix}").read():
                out.append(f"{name}: exit codes differ")
        diff_json(load_report(open(f"{da}/{name}.json").read(), f"{da}/{name}.json"),
                  load_report(open(f"{db}/{name}.json").read(), f"{db}/{name}.json"), name, out)
        compared += 1
        for f in files:
            if f.endswith(".h5"):
                diff_episode(f"{da}/{f}", f"{db}/{f}", out)
            elif open(f"{da}/{f}").read().replace(da, "") != open(f"{db}/{f}").read().replace(db, ""):
                out.append(f"{f}: the files differ")
    for line in out:
        print(line)
    print(f"{compared} runs compared: {'the same' if not out else str(len(out)) + ' differences'}")
    return 1 if out else 0


def main(argv):
    if len(argv) == 4 and argv[1] == "record":
        record(os.path.abspath(argv[2]), os.path.abspath(argv[3]))
        return 0
    if len(argv) == 4 and argv[1] == "compare":
        return compare(argv[2], argv[3])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
