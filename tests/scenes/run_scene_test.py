#!/usr/bin/python3
"""Run one scene test: granbath on a .prm file, then check its expectations.

A scene test file opens with a comment naming the physics and the exact answer
it expects, then carries its checks as comments (deal.II ignores them):

  # expect: <python boolean expression over summary.json>
      top-level keys are names (T_tr, a2, theory, effects, ...); all must hold.
      `registry` is `granbath --registry` (the registered gas models and
      tasks), so that expectations never copy those lists.
  # expect-error: <regex>
      the run must fail with exit status 1 and exactly one `granbath: error`
      line on stderr (a crash, an abort or a signal is not a clear error),
      stderr must match, and the output directory must not exist afterwards
      or be left as it was (nothing half-written).
  # expect-error-absent: <regex>
      (with expect-error) stderr must not match (advice the run does not need).
  # output: <path>    (optional) use this as --output instead of a fresh temporary dir;
      relative paths are taken relative to the test's working directory.
  # run-scene: <path> (optional) run granbath on this path instead of the test
      file itself (to test a missing scene file).

A scene whose text sets `Checks` in `subsection Expectations` (value +-
tolerance checks, docs/accuracy.md "Regression checks") is run through
`granbath --check`: its table must pass (exit 0), then the `# expect:` lines
(relations, formulas, one-sided bounds, non-numeric keys) are evaluated as well.
A scene with expectations needs no `# expect:` line.

Usage: run_scene_test.py GRANBATH SCENE.prm
"""
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile


def main():
    granbath, scene = os.path.abspath(sys.argv[1]), sys.argv[2]
    expects, errors, absent, output, target = [], [], [], None, None
    with open(scene) as f:
        for line in f:
            m = re.match(r"#\s*expect:\s*(.+)$", line)
            if m:
                expects.append(m.group(1).strip())
            m = re.match(r"#\s*expect-error:\s*(.+)$", line)
            if m:
                errors.append(m.group(1).strip())
            m = re.match(r"#\s*expect-error-absent:\s*(.+)$", line)
            if m:
                absent.append(m.group(1).strip())
            m = re.match(r"#\s*output:\s*(.+)$", line)
            if m:
                output = os.path.abspath(m.group(1).strip())
            m = re.match(r"#\s*run-scene:\s*(.+)$", line)
            if m:
                target = m.group(1).strip()
    with open(scene) as f:
        checks = re.search(r"^\s*subsection\s+Expectations\s*$(?:(?!^\s*end\b).)*?^\s*set\s+Checks\s*=\s*\S",
                           f.read(), re.M | re.S) is not None
    if not expects and not errors and not checks:
        print(f"{scene}: no '# expect:' or '# expect-error:' lines and no Expectations: "
              "a test must check something")
        return 1

    work = tempfile.mkdtemp(prefix="granbath-scene-")
    outdir = output if output else os.path.join(work, "out")
    before = sorted(os.listdir(outdir)) if os.path.isdir(outdir) else None
    cmd = [granbath, target if target else os.path.abspath(scene), "--output", outdir]
    if checks:
        cmd.insert(1, "--check")
    run = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
    sys.stdout.write(run.stdout)
    sys.stderr.write(run.stderr)
    status = 0
    try:
        if errors:
            if run.returncode != 1:
                print(f"FAIL: expected a clear error (exit 1), got exit {run.returncode}")
                status = 1
            for pattern in errors:
                if not re.search(pattern, run.stderr):
                    print(f"FAIL: stderr does not match /{pattern}/")
                    status = 1
            for pattern in absent:
                if re.search(pattern, run.stderr):
                    print(f"FAIL: stderr matches /{pattern}/, advice the run does not need")
                    status = 1
            error_lines = [l for l in run.stderr.splitlines() if "granbath: error" in l]
            if len(error_lines) != 1:
                print(f"FAIL: the error must be reported in exactly one 'granbath: error' "
                      f"line, got {len(error_lines)}")
                status = 1
            if "Stacktrace" in run.stderr or "stacktrace" in run.stderr:
                print("FAIL: a user error must not print a stack trace")
                status = 1
            after = sorted(os.listdir(outdir)) if os.path.isdir(outdir) else None
            if after != before:
                print(f"FAIL: output left behind: {after} (before: {before})")
                status = 1
            if status == 0:
                print(f"PASS: failed as expected with exit {run.returncode}")
            return status

        if run.returncode != 0:
            print(f"FAIL: granbath {'--check ' if checks else ''}exited {run.returncode}")
            return 1
        if checks:
            if "check passed" not in run.stdout:
                print("FAIL: granbath --check printed no verdict")
                return 1
            print("ok   granbath --check: " + run.stdout.strip().splitlines()[-1])
        with open(os.path.join(outdir, "summary.json")) as f:
            summary = json.load(f)
        names = {"__builtins__": {}, "math": math, "abs": abs, "min": min, "max": max,
                 "len": len, "any": any, "all": all, "zip": zip}
        names.update(summary)
        names["registry"] = json.loads(subprocess.run(
            [granbath, "--registry"], capture_output=True, text=True, check=True).stdout)
        for e in expects:
            ok = bool(eval(e, names))
            print(("ok   " if ok else "FAIL ") + e)
            status |= 0 if ok else 1
        return status
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
