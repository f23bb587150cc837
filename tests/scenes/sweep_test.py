#!/usr/bin/python3
"""Tests of Task = sweep (docs/sweeps.md), one ctest test per case:

  equals SCENE     every row of sweep.csv/sweep.json equals, bitwise, the
                   summary.json of the single run of SCENE with Task = the base
                   task and the point's values written in (all scalars but
                   timings and the scene path); the point's own directory holds
                   that same summary; sweep.png is a PNG when plotted.
  failing SCENE    a point the scene's checks reject is recorded (status
                   failed, its message) and the others complete; exit status 3
                   and one line saying so. Run with GRANBATH_PYTHON pointing
                   nowhere: the plot is skipped with a warning, nothing fails.
  resume SCENE     delete one point's summary.json and corrupt another's:
                   the rerun recomputes exactly those two (log lines, mtimes)
                   and sweep.csv equals the first run's (but timings); a
                   changed non-swept parameter recomputes every point.
  interrupt SCENE  kill the sweep (SIGKILL) once it has started the second
                   point; the rerun recomputes only the points not complete
                   and ends with the sweep.csv of an uninterrupted run.
  theory SCENE     (Sweep/Theory curve = auto over Physics/Restitution
                   coefficient) sweep_theory.csv: its values span the entry's
                   range [0, 1]; where a value is a swept point's, every theory
                   column equals that point's theory.* bitwise; at alpha = 1
                   T_tr = T_b (elastic: T_g = T_b) and D_tr = T_tr/Gamma to
                   1e-14; the minimum of D_tr over alpha lies in [0.55, 0.60]
                   (docs/physics.md, misprint 6); sweep.json names the file;
                   sweep.png is a PNG.

Usage: sweep_test.py GRANBATH CASE SCENE
"""
import csv
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

TIMING = re.compile(r"(time_s|seconds|per_second)$")
NOT_SUMMARY = {"point", "directory", "status", "error"}


def run(granbath, scene, out, env=None):
    r = subprocess.run([granbath, scene, "--output", out], capture_output=True, text=True,
                       env=env)
    return r


def flatten(node, prefix, out):
    """As the sweep flattens a summary: objects joined by '.', short numeric arrays."""
    for k, v in node.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            flatten(v, key, out)
        elif isinstance(v, list):
            if len(v) <= 4 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                   for x in v):
                for i, x in enumerate(v):
                    out[f"{key}.{i}"] = x
        else:
            out[key] = v
    return out


def load(path):
    with open(path) as f:
        return json.load(f)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def single_scene(scene, sweep, values, work, name):
    """The scene as a user would write one point of it: Task = the base task, the
    Sweep block removed, the swept values set at the end; includes made absolute."""
    base = os.path.dirname(os.path.abspath(scene))
    lines, in_sweep = [], False
    with open(scene) as f:
        for line in f:
            s = line.strip()
            if s.startswith("subsection Sweep"):
                in_sweep = True
                continue
            if in_sweep:
                in_sweep = s != "end"
                continue
            if s.startswith("include "):
                line = "include " + os.path.join(base, s[len("include "):].strip()) + "\n"
            if re.match(r"set\s+Task\s*=", s):
                line = f"set Task = {sweep['base_task']}\n"
            lines.append(line)
    for p, v in zip(sweep["parameters"], values):
        *subs, entry = p["path"].split("/")
        lines += [f"subsection {s}\n" for s in subs]
        lines.append(f"  set {entry} = {v}\n")
        lines += ["end\n" for _ in subs]
    path = os.path.join(work, name + ".prm")
    with open(path, "w") as f:
        f.writelines(lines)
    return path


def fail(message):
    print("FAIL: " + message)
    return 1


def same_but_timing(a, b):
    """Two sweep.csv tables equal in every field but the timing columns."""
    if a[0] != b[0] or len(a) != len(b):
        return False
    keep = [i for i, c in enumerate(a[0]) if not TIMING.search(c)]
    return all([r[i] for i in keep] == [s[i] for i in keep] for r, s in zip(a[1:], b[1:]))


def point_lines(stdout):
    """{point index: 'ok' | 'complete, not recomputed'} from the sweep's log lines."""
    out = {}
    for m in re.finditer(r"sweep point (\d+)/\d+ \(.*?\): (ok|complete, not recomputed)",
                         stdout):
        out[int(m.group(1)) - 1] = m.group(2)
    return out


def case_equals(granbath, scene, work):
    out = os.path.join(work, "sweep")
    r = run(granbath, scene, out)
    sys.stdout.write(r.stdout + r.stderr)
    if r.returncode != 0:
        return fail(f"sweep exited {r.returncode}")
    sweep = load(os.path.join(out, "sweep.json"))
    table = read_csv(os.path.join(out, "sweep.csv"))
    header, rows = table[0], table[1:]
    n = 1
    for p in sweep["parameters"]:
        n *= len(p["values"])
    if len(sweep["points"]) != n or len(rows) != n or n < 3:
        return fail(f"{len(rows)} rows, expected {n} (>= 3)")
    status = 0
    firsts = set()
    for i, row in enumerate(sweep["points"]):
        csv_row = dict(zip(header, rows[i]))
        values = [csv_row[p["path"]] for p in sweep["parameters"]]
        single = os.path.join(work, f"single_{i}")
        s = run(granbath, single_scene(scene, sweep, values, work, f"single_{i}"), single)
        if s.returncode != 0:
            sys.stdout.write(s.stderr)
            return fail(f"single run {i} exited {s.returncode}")
        expected = flatten(load(os.path.join(single, "summary.json")), "", {})
        own = flatten(load(os.path.join(out, row["directory"], "summary.json")), "", {})
        keys = {k for k in row if k not in NOT_SUMMARY and k not in
                [p["path"] for p in sweep["parameters"]] and row[k] is not None}
        compared = 0
        for k in sorted(set(expected) | keys):
            # provenance: the point's own summary.json has it, the rows do not
            if TIMING.search(k) or k == "scene" or k.startswith("provenance."):
                continue
            if k not in keys and expected.get(k) is None:
                continue
            a, b, c = row.get(k), expected.get(k), own.get(k)
            # bitwise: the same JSON value (floats compare by ==), in json and csv
            csv_ok = csv_row.get(k) == ("" if b is None else
                                        b if isinstance(b, str) else json.dumps(b))
            if isinstance(b, float):
                csv_ok = float(csv_row.get(k, "nan")) == b
            if not (a == b and c == b and type(a) is type(b) and csv_ok):
                print(f"FAIL point {i} {k}: sweep {a!r} (csv {csv_row.get(k)!r}), "
                      f"point dir {c!r}, single run {b!r}")
                status = 1
            compared += 1
        firsts.add(row["T_tr"])
        print(f"point {i} {values}: {compared} values equal to the single run")
        if compared < 20 or row["status"] != "ok":
            return fail(f"point {i}: only {compared} values compared, status {row['status']}")
    if len(firsts) != n:
        return fail("T_tr is the same at different points: the swept value did not act")
    if sweep["plot_quantities"]:
        png = os.path.join(out, "sweep.png")
        with open(png, "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                return fail("sweep.png is not a PNG")
        print("ok   sweep.png is a PNG")
    summary = load(os.path.join(out, "summary.json"))
    if summary.get("plot") != ("sweep.png" if sweep["plot_quantities"] else
                               "skipped: no Sweep/Plot quantities"):
        return fail(f"summary.json plot = {summary.get('plot')!r}")
    if summary["task"] != "sweep" or summary["sweep"]["n_ok"] != n:
        return fail("the sweep's summary.json does not report all points ok")
    return status


def case_theory(granbath, scene, work):
    out = os.path.join(work, "sweep")
    r = run(granbath, scene, out)
    sys.stdout.write(r.stdout + r.stderr)
    if r.returncode != 0:
        return fail(f"sweep exited {r.returncode}")
    sweep = load(os.path.join(out, "sweep.json"))
    info = sweep["theory_curve"]
    path = sweep["parameters"][0]["path"]
    table = read_csv(os.path.join(out, info["file"]))
    header, rows = table[0], [dict(zip(table[0], row)) for row in table[1:]]
    alphas = [float(row[path]) for row in rows]
    print(f"{info['file']}: {len(rows)} rows over {path} = {alphas[0]} .. {alphas[-1]}, "
          f"{len(header) - 1} theory columns")
    if alphas[0] != 0 or alphas[-1] != 1 or len(rows) != 201 or info["n_skipped"] != 0:
        return fail(f"the curve does not span [0, 1] in 201 values: {info}")
    met = 0
    for point in sweep["points"]:
        row = next((r for r in rows if float(r[path]) == point[path]), None)
        if row is None:
            return fail(f"no curve value at the point {path} = {point[path]}")
        for k in header[1:]:
            if point.get(k) is None or float(row[k]) != point[k]:
                return fail(f"{k} at {path} = {point[path]}: curve {row[k]}, point {point.get(k)}")
        met += 1
    print(f"ok   at the {met} points every theory column equals the point's bitwise")
    elastic = rows[-1]
    T_tr, D_tr, Gamma = (float(elastic[k]) for k in ("theory.T_tr", "theory.D_tr",
                                                      "theory.Gamma"))
    print(f"alpha = 1: T_tr = {T_tr!r}, D_tr = {D_tr!r}, T_tr/Gamma = {T_tr / Gamma!r}")
    if abs(T_tr - 1) > 1e-14 or abs(D_tr - T_tr / Gamma) > 1e-14:
        return fail("the elastic limit is not T_tr = T_b = 1, D_tr = T_tr/Gamma")
    D = [float(r["theory.D_tr"]) for r in rows]
    at = alphas[D.index(min(D))]
    print(f"minimum of D_tr over alpha at {at} (D_tr = {min(D)!r})")
    if not 0.55 <= at <= 0.60:
        return fail(f"the minimum of D_tr sits at alpha = {at}, not near 0.57")
    with open(os.path.join(out, "sweep.png"), "rb") as f:
        if f.read(8) != b"\x89PNG\r\n\x1a\n":
            return fail("sweep.png is not a PNG")
    summary = load(os.path.join(out, "summary.json"))
    if summary["sweep"]["theory_curve"] != info or summary.get("plot") != "sweep.png":
        return fail("summary.json's sweep block does not name the theory curve, or no plot")
    return 0


def case_failing(granbath, scene, work):
    out = os.path.join(work, "sweep")
    env = dict(os.environ, GRANBATH_PYTHON="/nonexistent/python3")
    r = run(granbath, scene, out, env)
    sys.stdout.write(r.stdout + r.stderr)
    status = 0
    if r.returncode != 3:
        status = fail(f"exit status {r.returncode}, expected 3")
    final = [l for l in r.stderr.splitlines() if "sweep points failed" in l]
    if len(final) != 1 or not final[0].startswith("granbath: 1 of 3 sweep points failed"):
        status = fail(f"expected one line '1 of 3 sweep points failed', got {final}")
    if "warning: no sweep.png" not in r.stderr:
        status = fail("a missing python must be a warning about sweep.png")
    sweep = load(os.path.join(out, "sweep.json"))
    rows = sweep["points"]
    if [p["status"] for p in rows] != ["ok", "failed", "ok"]:
        return fail(f"statuses {[p['status'] for p in rows]}")
    bad = rows[1]
    if "Packing fraction" not in bad["error"] or "close packing" not in bad["error"]:
        status = fail(f"the failed point's message: {bad['error']!r}")
    if bad["T_tr"] is not None or not bad["wall_time_s"] >= 0:
        status = fail("a failed point has no results but its wall time")
    for p, phi in zip([rows[0], rows[2]], [0.02, 0.05]):
        if p["physics.phi"] != phi or not abs(p["T_tr"] / p["theory.T_tr"] - 1) < 1e-6:
            status = fail(f"point {p['point']}: phi {p['physics.phi']}, T_tr {p['T_tr']}")
    if os.path.exists(os.path.join(out, bad["directory"], "summary.json")):
        status = fail("the failed point left a summary.json")
    table = read_csv(os.path.join(out, "sweep.csv"))
    header = table[0]
    if len(table) != 4 or table[2][header.index("status")] != "failed" or \
            "close packing" not in table[2][header.index("error")]:
        status = fail("sweep.csv does not record the failed point")
    if load(os.path.join(out, "summary.json"))["sweep"]["n_failed"] != 1:
        status = fail("summary.json: n_failed != 1")
    if os.path.exists(os.path.join(out, "sweep.png")):
        status = fail("sweep.png without python")
    if status == 0:
        print("PASS: failed point recorded, others complete, exit 3")
    return status


def case_resume(granbath, scene, work):
    out = os.path.join(work, "sweep")
    r = run(granbath, scene, out)
    if r.returncode != 0:
        sys.stdout.write(r.stdout + r.stderr)
        return fail(f"first run exited {r.returncode}")
    first = read_csv(os.path.join(out, "sweep.csv"))
    dirs = [p["directory"] for p in load(os.path.join(out, "sweep.json"))["points"]]
    summaries = [os.path.join(out, d, "summary.json") for d in dirs]
    mtime0 = os.stat(summaries[0]).st_mtime_ns
    os.remove(summaries[1])
    with open(summaries[2], "r+") as f:  # a truncated marker
        f.truncate(40)
    time.sleep(0.05)
    r = run(granbath, scene, out)
    sys.stdout.write(r.stdout + r.stderr)
    status = 0
    if r.returncode != 0:
        return fail(f"rerun exited {r.returncode}")
    lines = point_lines(r.stdout)
    if lines != {0: "complete, not recomputed", 1: "ok", 2: "ok"}:
        status = fail(f"rerun: expected only points 1 and 2 recomputed, log says {lines}")
    if os.stat(summaries[0]).st_mtime_ns != mtime0:
        status = fail("point 0's summary.json was rewritten")
    second = read_csv(os.path.join(out, "sweep.csv"))
    if not same_but_timing(first, second):
        status = fail("the resumed sweep.csv differs from the first")
    if second[1] != first[1]:
        status = fail("the not-recomputed row changed (even its wall time must not)")
    # Any other change of the scene changes the points' parameters: all recomputed.
    with open(scene) as f:
        text = f.read()
    base = os.path.dirname(os.path.abspath(scene))
    text = re.sub(r"include (\S+)", lambda m: "include " + os.path.join(base, m.group(1)),
                  text)
    changed = os.path.join(work, "changed.prm")
    with open(changed, "w") as f:
        f.write(text + "subsection Mesh\n  set Number of thermal speeds = 9\nend\n")
    r = run(granbath, changed, out)
    lines = point_lines(r.stdout)
    if r.returncode != 0 or lines != {0: "ok", 1: "ok", 2: "ok"}:
        sys.stdout.write(r.stdout + r.stderr)
        status = fail(f"changed scene: expected every point recomputed, log says {lines}")
    if status == 0:
        print("PASS: only incomplete points recomputed, sweep.csv as before; "
              "a changed scene recomputes all")
    return status


def case_interrupt(granbath, scene, work):
    reference = os.path.join(work, "reference")
    r = run(granbath, scene, reference)
    if r.returncode != 0:
        sys.stdout.write(r.stdout + r.stderr)
        return fail(f"uninterrupted run exited {r.returncode}")
    out = os.path.join(work, "sweep")
    p = subprocess.Popen([granbath, scene, "--output", out], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None:
        if os.path.isdir(out) and any(d.startswith("point_001") for d in os.listdir(out)):
            p.send_signal(signal.SIGKILL)
            break
        time.sleep(0.002)
    p.wait()
    if p.returncode != -signal.SIGKILL:
        return fail(f"the sweep was not killed mid-way (exit {p.returncode}); "
                    "its points are too fast for this test")
    done = sorted(d for d in os.listdir(out)
                  if os.path.exists(os.path.join(out, d, "summary.json")))
    print(f"killed; complete points: {done}")
    if not done or not done[0].startswith("point_000") or len(done) > 2:
        return fail("expected point 0 complete and not all points at the kill")
    r = run(granbath, scene, out)
    sys.stdout.write(r.stdout + r.stderr)
    if r.returncode != 0:
        return fail(f"resumed run exited {r.returncode}")
    lines = point_lines(r.stdout)
    expected = {i: ("complete, not recomputed" if any(d.startswith(f"point_{i:03d}")
                                                      for d in done) else "ok")
                for i in range(3)}
    status = 0
    if lines != expected:
        status = fail(f"resume: expected {expected}, log says {lines}")
    if not same_but_timing(read_csv(os.path.join(reference, "sweep.csv")),
                           read_csv(os.path.join(out, "sweep.csv"))):
        status = fail("the resumed sweep.csv differs from the uninterrupted one")
    if status == 0:
        print("PASS: killed sweep resumed, equal to the uninterrupted run")
    return status


def main():
    granbath, case, scene = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
    work = tempfile.mkdtemp(prefix="granbath-sweep-")
    try:
        return {"equals": case_equals, "failing": case_failing, "resume": case_resume,
                "interrupt": case_interrupt, "theory": case_theory}[case](granbath, scene, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
