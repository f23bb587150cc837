#!/usr/bin/python3
"""granbath --check and --record (docs/accuracy.md, "Regression checks").

Usage: check_test.py GRANBATH CASE [SCENE.prm]

Cases, each on a copy of the scene in a temporary directory:
  wrong           a deliberately wrong expectation (T_tr off by 10 tolerances
                  among right ones): exit 1, its table row says FAIL with
                  deviation 10, the last line names T_tr and only T_tr.
  record          --record writes the run's values into the scene, changing
                  only the expected numbers (every other byte, tolerances
                  included, identical; no temporary file left) and adding one
                  line after Checks, `set Recorded by = ` the first words of
                  `granbath --version`; the numbers are the summary's within a
                  thousandth of their tolerance; then --check passes without a
                  note; a second --record changes nothing.
  no-expectations --check and --record on a scene without expectations: one
                  line naming the fix, exit 1, nothing written.
  all-quantities  SCENE's every numeric summary.json leaf (timings aside) as an
                  expectation: validation accepts each (the quantity table of
                  app/check.cc covers what the task writes), --record then
                  --check passes (the run is reproducible).
  validate        the malformed-expectation scenes under --validate: one line,
                  exit 1 (the same scenes run as scene tests through --check).
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
PHYSICS = os.path.join(HERE, "..", "..", "parameters", "include", "paper_physics.prm")

# The bath alone on an M = 5 intruder: the Maxwellian at T_b = 1, a2 = 0
# (bath_only.prm); a coarse mesh keeps it to a second.
BATH_SCENE = f"""# bath alone, M = 5: T_tr = T_b = 1, a2 = 0
include {os.path.abspath(PHYSICS)}
set Task = stationary
subsection Physics
  set Intruder mass = 5
end
subsection Effects
  set Gas model = none
end
subsection Discretization
  set Element degree = 2
end
subsection Output
  set Progress = false
end
"""


def run(granbath, *args, cwd=None):
    r = subprocess.run([granbath, *args], capture_output=True, text=True, cwd=cwd)
    return r


def fail(message):
    print("FAIL: " + message)
    return 1


def case_wrong(granbath, work):
    scene = os.path.join(work, "wrong.prm")
    with open(scene, "w") as f:
        f.write(BATH_SCENE + "subsection Expectations\n"
                "  set Checks = T_tr = 1.00001 +- 1e-6, a2 = 0 +- 1e-8, mass = 1 +- 1e-12\nend\n")
    r = run(granbath, "--check", scene, "--output", os.path.join(work, "out"))
    print(r.stdout + r.stderr)
    if r.returncode != 1:
        return fail(f"exit {r.returncode}, expected 1")
    lines = r.stdout.strip().splitlines()
    rows = {l.split()[0]: l.split() for l in lines if l.split() and l.split()[0] in ("T_tr", "a2", "mass")}
    if rows.get("T_tr", [""])[-1] != "FAIL" or rows.get("a2", [""])[-1] != "pass" or rows.get("mass", [""])[-1] != "pass":
        return fail(f"table rows {rows}")
    deviation = float(rows["T_tr"][-2])
    if abs(deviation - 10) > 0.01:
        return fail(f"T_tr deviation {deviation}, expected 10 tolerances (T_tr = 1 to 1e-9)")
    if not re.search(r"check FAILED: T_tr \(1 of 3", lines[-1]):
        return fail(f"last line does not name T_tr alone: {lines[-1]}")
    print("PASS: wrong expectation fails with exit 1, names T_tr")
    return 0


def numbers_masked(text):
    """The Checks items with their expected numbers replaced by N."""
    return re.sub(r"(=\s*)[-+0-9.eE]+(\s*\+-)", r"\1N\2", text)


RECORDED_BY = re.compile(r"^  set Recorded by = (granbath \S+ \(commit (?:[0-9a-f]{12}|unknown)"
                         r"(?:, dirty)?\))\n", re.M)


def case_record(granbath, work):
    scene = os.path.join(work, "record.prm")
    checks = ("subsection Expectations\n"
              "  # a comment inside the block stays\n"
              "  set Checks = T_tr = 0 +- 1e-9 relative, \\\n"
              "               a2 = 17 +- 1e-8, \\\n"
              "               theory/Gamma = -3 +- 0,  mean_velocity/0 = 1e5 +- 1e-12\n"
              "end\n")
    original = BATH_SCENE + checks + "# trailing comment\n"
    with open(scene, "w") as f:
        f.write(original)
    out = os.path.join(work, "out")
    r = run(granbath, "--record", scene, "--output", out)
    print(r.stdout + r.stderr)
    if r.returncode != 0:
        return fail(f"--record exited {r.returncode}")
    with open(scene) as f:
        recorded = f.read()
    # the build that recorded: one line right after the Checks statement
    by = RECORDED_BY.findall(recorded)
    version = run(granbath, "--version").stdout.splitlines()[0]
    if len(by) != 1 or not version.startswith(by[0] + " "):
        return fail(f"Recorded by {by}, expected one line with {version!r} less its build type")
    if not re.search(r"theory/Gamma = \S+ \+- 0,  mean_velocity/0 = \S+ \+- 1e-12\n"
                     r"  set Recorded by = ", recorded):
        return fail("Recorded by is not the line after Checks:\n" + recorded)
    if numbers_masked(RECORDED_BY.sub("", recorded)) != numbers_masked(original) or \
            recorded == original:
        return fail("--record changed more than the expected numbers:\n" + recorded)
    if any(n.endswith(".tmp") or "probe" in n for n in os.listdir(work)):
        return fail(f"temporary file left: {os.listdir(work)}")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    values = dict(re.findall(r"([\w/]+)\s*=\s*([-+0-9.eE]+)\s*\+-", recorded.split("set Checks")[1]))
    truth = {"T_tr": summary["T_tr"], "a2": summary["a2"], "theory/Gamma": summary["theory"]["Gamma"],
             "mean_velocity/0": summary["mean_velocity"][0]}
    tolerance = {"T_tr": 1e-9 * abs(summary["T_tr"]), "a2": 1e-8, "theory/Gamma": 0, "mean_velocity/0": 1e-12}
    for q, v in truth.items():
        if abs(float(values[q]) - v) > 1e-3 * tolerance[q]:
            return fail(f"{q} recorded as {values[q]}, the run has {v!r}")
    print("ok   recorded values:", values)
    r = run(granbath, "--check", scene, "--output", out)
    print(r.stdout + r.stderr)
    if r.returncode != 0 or "check passed: all 4 expectations hold" not in r.stdout:
        return fail(f"--check after --record exited {r.returncode}")
    if "note:" in r.stdout:
        return fail("--check of a baseline this build recorded printed a note")
    r = run(granbath, "--record", scene, "--output", out)
    with open(scene) as f:
        again = f.read()
    if r.returncode != 0 or again != recorded:
        return fail("a second --record changed the file")
    print("PASS: --record rewrites only the numbers, then --check passes")
    return 0


def case_no_expectations(granbath, work):
    scene = os.path.join(work, "plain.prm")
    with open(scene, "w") as f:
        f.write(BATH_SCENE)
    status = 0
    for option in ("--check", "--record"):
        out = os.path.join(work, "out" + option)
        r = run(granbath, option, scene, "--output", out)
        print(r.stdout + r.stderr)
        lines = r.stderr.strip().splitlines()
        if r.returncode != 1 or len(lines) != 1 or r.stdout:
            status |= fail(f"{option}: exit {r.returncode}, stderr {lines}, stdout {r.stdout!r}")
        elif not re.search(option + r": the scene has no expectations; add subsection "
                           r"Expectations with set Checks", lines[0]):
            status |= fail(f"{option}: message {lines[0]}")
        if os.path.exists(out):
            status |= fail(f"{option} wrote {out}")
        with open(scene) as f:
            if f.read() != BATH_SCENE:
                status |= fail(f"{option} changed the scene")
    if status == 0:
        print("PASS: no expectations is a one-line error, nothing written")
    return status


TIMING = re.compile(r"time_s$|wall|seconds|per_second")


def leaves(node, prefix=""):
    if isinstance(node, dict):
        for k, v in node.items():
            # a sweep row's swept-parameter column (Physics/Intruder mass) is
            # an input and cannot be named in a path
            if "/" not in k and " " not in k:
                yield from leaves(v, prefix + k + "/")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            if isinstance(v, (dict, list)):
                yield from leaves(v, prefix + str(i) + "/")
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                yield prefix + str(i)
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield prefix[:-1]


def case_all_quantities(granbath, work, source):
    scene = os.path.join(work, "all.prm")
    with open(source) as f:
        text = f.read()
    # includes are relative to the source scene
    text = re.sub(r"^(\s*include\s+)(\S+)", lambda m: m.group(1) + os.path.join(
        os.path.dirname(os.path.abspath(source)), m.group(2)), text, flags=re.M)
    # the scene's own expectations make way for the full list
    text = re.sub(r"^subsection Expectations\n.*?^end\n", "", text, flags=re.M | re.S)
    out = os.path.join(work, "out")
    with open(scene, "w") as f:
        f.write(text)
    r = run(granbath, scene, "--output", out)
    if r.returncode != 0:
        print(r.stdout + r.stderr)
        return fail(f"plain run exited {r.returncode}")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    quantities = [q for q in leaves(summary) if not TIMING.search(q)]
    print(f"{len(quantities)} numeric quantities: {' '.join(quantities)}")
    with open(scene, "w") as f:
        f.write(text + "subsection Expectations\n  set Checks = " +
                ", \\\n    ".join(q + " = 0 +- 0" for q in quantities) + "\nend\n")
    r = run(granbath, "--record", scene, "--output", out)
    print(r.stdout + r.stderr)
    if r.returncode != 0:
        return fail(f"--record exited {r.returncode} (a quantity the table does not know?)")
    r = run(granbath, "--check", scene, "--output", out)
    print(r.stdout[-3000:] + r.stderr)
    if r.returncode != 0 or f"all {len(quantities)} expectations hold" not in r.stdout:
        return fail(f"--check exited {r.returncode}")
    if "sweep" in summary:
        with open(os.path.join(out, "summary.json")) as f:
            sweep = json.load(f)["sweep"]
        # --record and --check reran the sweep into the same directory: the
        # changed Expectations must not have made the complete points stale
        if sweep["n_not_recomputed"] != sweep["n_points"]:
            return fail(f"the sweep recomputed points after --record: {sweep}")
        print(f"ok   {sweep['n_points']} sweep points not recomputed by --record, --check")
    print(f"PASS: all {len(quantities)} quantities known, recorded and checked")
    return 0


def case_validate(granbath, work):
    status = 0
    bad = sorted(n for n in os.listdir(HERE) if n.startswith("bad_expectation_"))
    if len(bad) < 4:
        return fail(f"expected the bad_expectation_*.prm scenes, found {bad}")
    for name in bad:
        path = os.path.join(HERE, name)
        with open(path) as f:
            pattern = re.search(r"#\s*expect-error:\s*(.+)$", f.read(), re.M).group(1).strip()
        r = run(granbath, "--validate", path, cwd=work)
        lines = r.stderr.strip().splitlines()
        ok = r.returncode == 1 and len(lines) == 1 and re.search(pattern, lines[0]) and not r.stdout
        print(("ok   " if ok else "FAIL ") + f"{name}: {lines}")
        status |= 0 if ok else 1
    return status


def main():
    granbath, case = os.path.abspath(sys.argv[1]), sys.argv[2]
    work = tempfile.mkdtemp(prefix="granbath-check-")
    try:
        if case == "wrong":
            return case_wrong(granbath, work)
        if case == "record":
            return case_record(granbath, work)
        if case == "no-expectations":
            return case_no_expectations(granbath, work)
        if case == "all-quantities":
            return case_all_quantities(granbath, work, sys.argv[3])
        if case == "validate":
            return case_validate(granbath, work)
        return fail(f"unknown case {case}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
