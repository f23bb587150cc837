#!/usr/bin/python3
"""Tests of Task = convergence's files (docs/accuracy.md, "Work-precision task").

  files SCENE      work_precision.csv and work_precision.json hold the same rungs
                   (same columns, every number equal to 1e-15 relative, empty
                   cells = null), the JSON's column list is the CSV header,
                   summary.json's per-quantity lists are the JSON's columns, each
                   error is |value - reference| with the reference the JSON names,
                   and work_precision.png is a PNG.
  noplot SCENE     with GRANBATH_PYTHON pointing nowhere the run still succeeds,
                   writes the CSV and JSON, warns once that there is no
                   work_precision.png, and writes none.

Usage: convergence_test.py GRANBATH CASE SCENE
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile


def run(granbath, scene, out, env=None):
    return subprocess.run([granbath, scene, "--output", out], capture_output=True,
                          text=True, env=env)


def close(a, b):
    if a is None or b is None:
        return a is None and b is None
    return a == b or abs(a - b) <= 1e-15 * max(abs(a), abs(b))


def check_files(out):
    failures = []
    with open(os.path.join(out, "work_precision.json")) as f:
        table = json.load(f)
    with open(os.path.join(out, "work_precision.csv")) as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    if header != table["columns"]:
        failures.append(f"CSV header {header} != JSON columns {table['columns']}")
    if len(body) != len(table["rungs"]) or len(body) < 2:
        failures.append(f"{len(body)} CSV rows, {len(table['rungs'])} JSON rungs")
    for row, rung in zip(body, table["rungs"]):
        for name, text in zip(header, row):
            value = None if text == "" else float(text)
            if not close(value, rung.get(name)):
                failures.append(f"rung {rung['rung']} {name}: CSV {text} JSON {rung.get(name)}")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)["convergence"]
    for q in table["quantities"]:
        ref = table["reference"][q]
        if summary["quantities"][q]["reference"] != ref:
            failures.append(f"{q}: summary reference differs from the JSON's")
        for k, rung in enumerate(table["rungs"]):
            if not close(summary["quantities"][q]["errors"][k], rung[q + "_error"]):
                failures.append(f"{q} rung {k}: summary error differs from the JSON's")
            last = k + 1 == len(table["rungs"])
            if ref["kind"] == "finest" and last:
                if rung[q + "_error"] is not None:
                    failures.append(f"{q}: the finest rung, its own reference, has an error")
                continue
            expected = abs(rung[q] - ref["value"])
            if not close(rung[q + "_error"], expected):
                failures.append(f"{q} rung {k}: error {rung[q + '_error']} != |value - "
                                f"reference| = {expected}")
    with open(os.path.join(out, "work_precision.png"), "rb") as f:
        if f.read(8) != b"\x89PNG\r\n\x1a\n":
            failures.append("work_precision.png is not a PNG")
    return failures


def main():
    granbath, case, scene = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
    out = os.path.join(tempfile.mkdtemp(prefix="granbath-convergence-"), "out")
    env = dict(os.environ)
    if case == "noplot":
        env["GRANBATH_PYTHON"] = "/nonexistent/python3"
    r = run(granbath, scene, out, env)
    sys.stdout.write(r.stdout)
    sys.stderr.write(r.stderr)
    if r.returncode != 0:
        print(f"FAIL: exit {r.returncode}")
        return 1
    failures = []
    if case == "files":
        failures = check_files(out)
    elif case == "noplot":
        for name in ("work_precision.csv", "work_precision.json", "summary.json"):
            if not os.path.isfile(os.path.join(out, name)):
                failures.append(f"{name} missing")
        if os.path.exists(os.path.join(out, "work_precision.png")):
            failures.append("work_precision.png written without python")
        if r.stderr.count("no work_precision.png") != 1:
            failures.append("expected one warning 'no work_precision.png' on stderr")
    else:
        failures.append(f"unknown case {case}")
    for f in failures:
        print("FAIL:", f)
    if not failures:
        print(f"PASS: {case}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
