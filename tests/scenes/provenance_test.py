#!/usr/bin/python3
"""What made a result (app/provenance.h; docs/scenes.md "Outputs",
docs/accuracy.md "Regression checks").

Usage: provenance_test.py GRANBATH CASE VERSION BUILD_TYPE DEAL_II_VERSION SOURCE_DIR

Cases:
  version  `granbath --version`, exit 0: the first line is `granbath VERSION
           (commit HASH[, dirty]) BUILD_TYPE`, VERSION and BUILD_TYPE CMake's,
           HASH 12 hex digits (the checkout's HEAD, when SOURCE_DIR is a git
           checkout: the build wrote the commit it was built from) or
           unknown; then deal.II (CMake's version of it), SUNDIALS, PETSc,
           Random123, each with a version.
  summary  a quick scene of every registered task (`granbath --registry`; a
           task without one here fails): its summary.json has the provenance
           block with exactly its keys, the same build as --version (full
           hash), cores = os.cpu_count(), mpi_size = 1; a sweep's points have
           it too and sweep.csv has no provenance column.
  note     --check of a baseline recorded by another build prints one note
           naming both, right before the table, and passes; a baseline without
           Recorded by (older than the entry) prints none; --record rewrites
           the entry in place (its indentation kept), and --check then
           prints none.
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

# A quick scene per task (a few seconds each).
TASK_SCENES = {
    "stationary": "bath_only.prm",
    "evolve": "check/evolve_short.prm",
    "monte-carlo": "mc_elastic_bath_M2.prm",
    "compare": "interrupt/compare_M100.prm",
    "sweep": "sweep/alpha_stationary.prm",
    "convergence": "convergence/files.prm",
}
KEYS = {"version", "commit", "dirty", "build_type", "dealii", "sundials", "petsc",
        "random123", "cores", "mpi_size"}
FIRST_LINE = re.compile(r"^granbath (\S+) \(commit ([0-9a-f]{12}|unknown)(, dirty)?\) (\S+)$")
LIBRARIES = ("deal.II", "SUNDIALS", "PETSc", "Random123")

# The bath alone on an M = 5 intruder: T_tr = T_b = 1 (bath_only.prm).
BATH_SCENE = f"""# bath alone, M = 5: T_tr = T_b = 1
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


def fail(message):
    print("FAIL: " + message)
    return 1


def run(granbath, *args):
    return subprocess.run([granbath, *args], capture_output=True, text=True)


def version_lines(granbath):
    r = run(granbath, "--version")
    print(r.stdout + r.stderr)
    return r, r.stdout.splitlines()


def case_version(granbath, version, build_type, deal_ii, source):
    r, lines = version_lines(granbath)
    if r.returncode != 0 or r.stderr or len(lines) != 1 + len(LIBRARIES):
        return fail(f"exit {r.returncode}, {len(lines)} lines, stderr {r.stderr!r}")
    m = FIRST_LINE.match(lines[0])
    if not m or m.group(1) != version or m.group(4) != build_type:
        return fail(f"first line {lines[0]!r}: want granbath {version} (commit ...) {build_type}")
    head = subprocess.run(["git", "-C", source, "rev-parse", "HEAD"], capture_output=True,
                          text=True)
    if head.returncode == 0 and m.group(2) != head.stdout.strip()[:12]:
        return fail(f"commit {m.group(2)}, the checkout's HEAD is {head.stdout.strip()} "
                    "(a commit since the last build? rebuild)")
    for name, line in zip(LIBRARIES, lines[1:]):
        if not re.match(re.escape(name) + r" (\d+\.\d+\S*|none|unknown)( \(.+\))?$", line):
            return fail(f"library line {line!r}, want '{name} VERSION'")
    if lines[1] != f"deal.II {deal_ii}":
        return fail(f"{lines[1]!r}, CMake found deal.II {deal_ii}")
    print("PASS: --version names the version, commit, build type and libraries")
    return 0


def expected_block(granbath):
    """The provenance block as --version describes the build."""
    _, lines = version_lines(granbath)
    m = FIRST_LINE.match(lines[0])
    versions = {name: line.split()[1] for name, line in zip(LIBRARIES, lines[1:])}
    return m, {"version": m.group(1), "build_type": m.group(4), "dealii": versions["deal.II"],
               "sundials": versions["SUNDIALS"],
               "petsc": None if versions["PETSc"] == "none" else versions["PETSc"],
               "random123": versions["Random123"], "cores": os.cpu_count(), "mpi_size": 1}


def check_block(where, block, m, expected):
    if not isinstance(block, dict) or set(block) != KEYS:
        return [f"{where}: provenance {block}"]
    problems = [f"{where}: {k} = {block[k]!r}, want {v!r}" for k, v in expected.items()
                if block[k] != v]
    short, dirty = m.group(2), m.group(3) is not None
    if short == "unknown":
        if block["commit"] != "unknown" or block["dirty"] is not None:
            problems.append(f"{where}: commit {block['commit']}, dirty {block['dirty']}")
    elif not (re.fullmatch(r"[0-9a-f]{40}", block["commit"]) and
              block["commit"].startswith(short) and block["dirty"] is dirty):
        problems.append(f"{where}: commit {block['commit']}, dirty {block['dirty']}; "
                        f"--version says {short}, dirty {dirty}")
    return problems


def case_summary(granbath, work):
    m, expected = expected_block(granbath)
    tasks = json.loads(run(granbath, "--registry").stdout)["tasks"]
    missing = [t for t in tasks if t not in TASK_SCENES]
    if missing:
        return fail(f"no quick scene for Task = {missing}: add one to TASK_SCENES")
    problems = []
    for task in tasks:
        out = os.path.join(work, task)
        r = run(granbath, os.path.join(HERE, TASK_SCENES[task]), "--output", out)
        if r.returncode != 0:
            problems.append(f"{task}: exit {r.returncode}: {r.stderr}")
            continue
        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
        if summary.get("task") != task:
            problems.append(f"{TASK_SCENES[task]} ran Task = {summary.get('task')}")
        found = check_block(task, summary.get("provenance"), m, expected)
        if task == "sweep":
            points = [d for d in sorted(os.listdir(out))
                      if os.path.isfile(os.path.join(out, d, "summary.json"))]
            for d in points:
                with open(os.path.join(out, d, "summary.json")) as f:
                    found += check_block(f"sweep point {d}", json.load(f).get("provenance"),
                                         m, expected)
            with open(os.path.join(out, "sweep.csv")) as f:
                header = f.readline()
            if not points or "provenance" in header:
                found.append(f"sweep: {len(points)} points, sweep.csv header {header!r}")
        print(("ok   " if not found else "FAIL ") + f"{task}: {summary.get('provenance')}")
        problems += found
    if problems:
        return fail("; ".join(problems))
    print(f"PASS: the summary.json of each of the {len(tasks)} tasks has the provenance block")
    return 0


def check_run(granbath, scene, out):
    r = run(granbath, "--check", scene, "--output", out)
    print(r.stdout + r.stderr)
    lines = r.stdout.splitlines()
    notes = [l for l in lines if l.startswith("granbath: note:")]
    return r, lines, notes


def case_note(granbath, work):
    this = re.sub(r" \S+$", "", version_lines(granbath)[1][0])  # less the build type
    other = "granbath 0.0.0 (commit 0123456789ab)"
    scene = os.path.join(work, "note.prm")
    out = os.path.join(work, "out")
    checks = "subsection Expectations\n  set Checks = T_tr = 1 +- 1e-6\n"
    with open(scene, "w") as f:
        f.write(BATH_SCENE + checks + f"  set Recorded by = {other}\nend\n")
    r, lines, notes = check_run(granbath, scene, out)
    want = f"granbath: note: the expectations were recorded by {other}; this is {this}"
    at = lines.index(notes[0]) if len(notes) == 1 else -1
    if r.returncode != 0 or at < 0 or not notes[0].startswith(want) or \
            not lines[at + 1].startswith("quantity"):
        return fail(f"exit {r.returncode}, notes {notes}: want {want!r} before the table")
    with open(scene, "w") as f:
        f.write(BATH_SCENE + checks + "end\n")
    r, lines, notes = check_run(granbath, scene, out)
    if r.returncode != 0 or notes:
        return fail(f"a baseline without Recorded by: exit {r.returncode}, notes {notes}")
    # the entry where the scene has it (here before Checks) is rewritten in place
    block = ("subsection Expectations\n    set Recorded by = {}\n"
             "  set Checks = T_tr = 1 +- 1e-6\nend\n")
    with open(scene, "w") as f:
        f.write(BATH_SCENE + block.format(other))
    r = run(granbath, "--record", scene, "--output", out)
    with open(scene) as f:
        recorded = f.read()
    tail = recorded[len(BATH_SCENE):]
    if r.returncode != 0 or not recorded.startswith(BATH_SCENE) or \
            re.sub(r"= [-+0-9.e]+ \+-", "= 1 +-", tail) != block.format(this):
        return fail(f"--record exit {r.returncode}; the scene's end: {tail!r}")
    r, lines, notes = check_run(granbath, scene, out)
    if r.returncode != 0 or notes:
        return fail(f"after --record: exit {r.returncode}, notes {notes}")
    print("PASS: another build's baseline gets one note; an old one and our own none")
    return 0


def main():
    granbath, case = os.path.abspath(sys.argv[1]), sys.argv[2]
    work = tempfile.mkdtemp(prefix="granbath-provenance-")
    try:
        if case == "version":
            return case_version(granbath, *sys.argv[3:7])
        if case == "summary":
            return case_summary(granbath, work)
        if case == "note":
            return case_note(granbath, work)
        return fail(f"unknown case {case}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
