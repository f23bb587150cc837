#!/usr/bin/python3
"""Several processes (docs/parallel.md): a scene run by `mpirun -np 2 granbath`
gives what one process gives, bitwise. One ctest test per case:

  same SCENE     run SCENE serially and with 2 ranks; every data file equal
                 byte for byte (a sweep: sweep.json's rows and every point's
                 files), summary.json equal in every value but wall times,
                 rates, threads, mpi_ranks and mpi_size
                 (provenance); the 2-rank summary says
                 mpi_ranks = 2 when the task shares its work (monte-carlo,
                 sweep) and provenance mpi_size = 2 for any task; the run's
                 banner is printed once (rank 0 talks).
                 With RTOL > 0 (a sweep of FE points: each rank's points run
                 on its share of the cores, and deal.II splits its vector
                 reductions by the thread count) numbers agree to RTOL x
                 max(1, |value|) instead of bitwise.
  bad SCENE      a bad scene under 2 ranks: a non-zero exit, the error line
                 once on stderr (rank 0 says it), no output directory.

Usage: mpi_test.py GRANBATH MPIRUN CASE SCENE shares|serial [RTOL]
"""
import json
import os
import re
import subprocess
import sys
import tempfile

VOLATILE = re.compile(r"(time_s|seconds|per_second)$|^(threads|mpi_ranks|mpi_size)$")


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def strip(node):
    if isinstance(node, dict):
        return {k: strip(v) for k, v in node.items() if not VOLATILE.search(k)}
    if isinstance(node, list):
        return [strip(v) for v in node]
    return node


def load(path):
    with open(path) as f:
        return json.load(f)


def files(directory):
    out = []
    for root, _, names in os.walk(directory):
        for n in names:
            out.append(os.path.relpath(os.path.join(root, n), directory))
    return sorted(out)


def close(x, y, rtol):
    """x == y, or for numbers when rtol > 0 within rtol x max(1, |x|, |y|)."""
    if rtol > 0 and isinstance(x, (int, float)) and isinstance(y, (int, float)) \
            and not isinstance(x, bool):
        # relative for the O(1) answers, absolute for round-off-sized ones
        # (a mean velocity of 1e-16, an error estimate of 1e-12)
        return x == y or abs(x - y) <= rtol * max(1.0, abs(x), abs(y))
    if isinstance(x, dict) and isinstance(y, dict):
        return x.keys() == y.keys() and all(close(x[k], y[k], rtol) for k in x)
    if isinstance(x, list) and isinstance(y, list):
        return len(x) == len(y) and all(close(a, b, rtol) for a, b in zip(x, y))
    return x == y


def number(text):
    try:
        return float(text)
    except ValueError:
        return text


def compare(serial, parallel, rtol):
    a, b = files(serial), files(parallel)
    if a != b:
        fail(f"files differ: {sorted(set(a) ^ set(b))}")
    for f in a:
        p, q = os.path.join(serial, f), os.path.join(parallel, f)
        name = os.path.basename(f)
        if name.endswith(".json"):
            x, y = strip(load(p)), strip(load(q))
            if not close(x, y, rtol):
                keys = [k for k in set(x) | set(y) if not close(x.get(k), y.get(k), rtol)]
                fail(f"{f} differs in {keys}")
        elif name == "sweep.csv" or name.endswith(".png"):
            continue  # wall-time columns (sweep.json's rows are compared) / image
        elif rtol > 0 and name.endswith(".csv"):
            rows = [[[number(v) for v in line.split(",")] for line in open(g)]
                    for g in (p, q)]
            if not close(rows[0], rows[1], rtol):
                fail(f"{f} differs by more than {rtol} x max(1, |value|)")
        elif open(p, "rb").read() != open(q, "rb").read():
            fail(f"{f} differs byte for byte")
    return len(a)


def main():
    granbath, mpirun, case, scene = sys.argv[1:5]
    shares = len(sys.argv) > 5 and sys.argv[5] == "shares"
    rtol = float(sys.argv[6]) if len(sys.argv) > 6 else 0.0
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_rmaps_base_oversubscribe="1")
    mpi = [mpirun, "-np", "2", "--oversubscribe", granbath]
    with tempfile.TemporaryDirectory() as tmp:
        if case == "bad":
            out = os.path.join(tmp, "bad")
            r = subprocess.run(mpi + [scene, "--output", out], capture_output=True,
                               text=True, env=env)
            lines = [l for l in r.stderr.splitlines() if l.startswith("granbath: error")]
            if r.returncode == 0 or len(lines) != 1 or os.path.exists(out):
                fail(f"exit {r.returncode}, {len(lines)} granbath error lines, output "
                     f"{'written' if os.path.exists(out) else 'absent'}: {r.stderr!r}")
            print(f"exit {r.returncode}: {lines[0]}")
            return
        serial, parallel = os.path.join(tmp, "serial"), os.path.join(tmp, "parallel")
        r = subprocess.run([granbath, scene, "--output", serial], capture_output=True,
                           text=True, env=env)
        if r.returncode != 0:
            fail(f"serial run exit {r.returncode}: {r.stderr}")
        serial_stdout = r.stdout
        r = subprocess.run(mpi + [scene, "--output", parallel], capture_output=True,
                           text=True, env=env)
        if r.returncode != 0:
            fail(f"2-rank run exit {r.returncode}: {r.stderr}")
        banner = serial_stdout.splitlines()[0]
        if r.stdout.splitlines().count(banner) != 1:
            fail(f"the banner {banner!r} is not once on stdout (rank 0 talks): "
                 f"{r.stdout!r}")
        ranks = load(os.path.join(parallel, "summary.json"))
        got = ranks.get("mpi_ranks", ranks.get("sweep", {}).get("mpi_ranks"))
        if shares and got != 2:
            fail(f"mpi_ranks = {got} in the 2-rank summary (want 2)")
        if not shares and got not in (None, 1):
            fail(f"mpi_ranks = {got} for a task rank 0 runs alone")
        # the processes granbath ran as, whoever did the work
        size = ranks.get("provenance", {}).get("mpi_size")
        if size != 2:
            fail(f"provenance mpi_size = {size} in the 2-rank summary (want 2)")
        n = compare(serial, parallel, rtol)
        print(f"{n} files equal between 1 and 2 ranks "
              f"({'bitwise' if rtol == 0 else f'to {rtol} relative'}; mpi_ranks = {got})")


if __name__ == "__main__":
    main()
