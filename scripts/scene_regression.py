#!/usr/bin/env python3
"""Run every shipped scene and compare the results of two builds.

    scene_regression.py run GRANBATH OUTDIR [--repo DIR] [--only PATTERN]
        runs every parameters/**/*.prm (except parameters/include/) of the
        repository DIR (default: this script's) with GRANBATH, results in
        OUTDIR/<scene path without .prm>/.
    scene_regression.py compare BASE NEW [--rtol 1e-12]
        compares summary.json and the CSV files of every scene found in BASE
        with NEW: numbers to the relative tolerance (Monte Carlo results,
        Task = monte-carlo, exactly), strings and structure exactly, timing
        and memory fields (summary keys, CSV columns by header) and the
        provenance block (which build ran) ignored. Exit 1 and a list of differences when they differ.

Used to show that a refactoring changes no result (docs/architecture.md).
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time

TIMING = ("time_s", "seconds", "per_second", "wall", "elapsed", "memory")
# summary.json's block that says which build ran: two builds differ in it
NOT_RESULTS = ("provenance",)


def scenes(repo):
    root = os.path.join(repo, "parameters")
    for d, _, files in sorted(os.walk(root)):
        if os.sep + "include" in d[len(root):] or d.endswith(os.sep + "include"):
            continue
        for f in sorted(files):
            if f.endswith(".prm"):
                yield os.path.relpath(os.path.join(d, f), repo)


def run(args):
    repo = os.path.abspath(args.repo)
    binary = os.path.abspath(args.granbath)
    failed = 0
    for scene in scenes(repo):
        if args.only and args.only not in scene:
            continue
        out = os.path.join(os.path.abspath(args.outdir), scene[:-4])
        start = time.time()
        r = subprocess.run([binary, scene, "--output", out], cwd=repo,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        print(f"{scene}: exit {r.returncode}, {time.time() - start:.1f} s", flush=True)
        if r.returncode != 0:
            failed += 1
            print(r.stderr.strip())
    return 1 if failed else 0


def is_timing(key):
    return any(t in key for t in TIMING)


def close(a, b, rtol):
    if a == b:
        return True
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return abs(a - b) <= rtol * max(abs(a), abs(b))


def compare_json(a, b, rtol, path, diffs):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in a:
            if is_timing(k) or k in NOT_RESULTS:
                continue
            if k not in b:
                diffs.append(f"{path}/{k}: missing in new")
            else:
                compare_json(a[k], b[k], rtol, f"{path}/{k}", diffs)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            diffs.append(f"{path}: length {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            compare_json(x, y, rtol, f"{path}[{i}]", diffs)
    elif isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or a is None:
        if a != b:
            diffs.append(f"{path}: {a!r} vs {b!r}")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if not close(float(a), float(b), rtol):
            diffs.append(f"{path}: {a!r} vs {b!r}")
    elif a != b:
        diffs.append(f"{path}: {a!r} vs {b!r}")


def compare_csv(fa, fb, rtol, name, diffs):
    with open(fa) as f:
        ra = list(csv.reader(f))
    with open(fb) as f:
        rb = list(csv.reader(f))
    if len(ra) != len(rb):
        diffs.append(f"{name}: {len(ra)} vs {len(rb)} rows")
        return
    # Timing and memory columns (named in the header row) are the machine's.
    skip = {j for j, h in enumerate(ra[0] if ra else []) if is_timing(h)}
    for i, (x, y) in enumerate(zip(ra, rb)):
        if len(x) != len(y):
            diffs.append(f"{name} row {i}: {len(x)} vs {len(y)} columns")
            continue
        for j, (p, q) in enumerate(zip(x, y)):
            if j in skip:
                continue
            try:
                if not close(float(p), float(q), rtol):
                    diffs.append(f"{name} row {i} column {j}: {p} vs {q}")
            except ValueError:
                if p != q:
                    diffs.append(f"{name} row {i} column {j}: {p!r} vs {q!r}")


def compare(args):
    n_scenes, all_diffs = 0, []
    for d, _, files in sorted(os.walk(args.base)):
        if "summary.json" not in files:
            continue
        n_scenes += 1
        rel = os.path.relpath(d, args.base)
        other = os.path.join(args.new, rel)
        with open(os.path.join(d, "summary.json")) as f:
            a = json.load(f)
        if not os.path.exists(os.path.join(other, "summary.json")):
            all_diffs.append(f"{rel}: no summary.json in new")
            continue
        with open(os.path.join(other, "summary.json")) as f:
            b = json.load(f)
        rtol = 0.0 if a.get("task") == "monte-carlo" else args.rtol
        diffs = []
        compare_json(a, b, rtol, rel + "/summary.json", diffs)
        for name in files:
            if name.endswith(".csv"):
                fb = os.path.join(other, name)
                if not os.path.exists(fb):
                    diffs.append(f"{rel}/{name}: missing in new")
                else:
                    compare_csv(os.path.join(d, name), fb, rtol, f"{rel}/{name}", diffs)
        print(f"{rel}: {'equal' if not diffs else str(len(diffs)) + ' differences'}")
        all_diffs += diffs
    for line in all_diffs[:200]:
        print("  " + line)
    print(f"{n_scenes} scenes compared, {len(all_diffs)} differences")
    return 1 if all_diffs or n_scenes == 0 else 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("granbath")
    r.add_argument("outdir")
    r.add_argument("--repo", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    r.add_argument("--only", default="")
    c = sub.add_parser("compare")
    c.add_argument("base")
    c.add_argument("new")
    c.add_argument("--rtol", type=float, default=1e-12)
    args = p.parse_args()
    return run(args) if args.command == "run" else compare(args)


if __name__ == "__main__":
    sys.exit(main())
