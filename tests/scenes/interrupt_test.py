#!/usr/bin/python3
"""Interruption and resume (docs/stability.md, "Interruption and resume"), one
ctest test per case:

  signal SCENE SIG   run SCENE once uninterrupted (the reference); run it again
                     and send SIG (INT or TERM) mid-run: exit status 128 + SIG,
                     one line on stderr naming --resume, summary.json with
                     "complete": false and the signal, the partial outputs (evolve:
                     timeseries.csv equal, bytewise, to the reference's first
                     rows, one per output time reached (all of them when the
                     signal came during the error estimate); monte-carlo: the batches
                     done, 0 < batches_done < batches, with finite error bars;
                     compare: the Monte Carlo or the rows done; stationary:
                     nothing, summary.json naming the phase it was stopped in,
                     "interrupted_during") and checkpoint.json.
                     Then granbath --resume DIR: exit 0, checkpoint.json gone,
                     every data file bytewise equal to the reference's and
                     summary.json equal in every value but wall times. Resuming
                     again is a one-line error (complete run), exit 1, and so is
                     resuming a directory that holds no run.
  checkpoint SCENE   the same with Output/Checkpoint interval = 0.01 minutes and
                     SIGKILL (no chance to write anything at the end): the timer
                     checkpoints alone let --resume end equal to the reference.
                     A staged scene with a line "# interrupt in stage: N" is
                     killed later until the checkpoint is of stage N.

  sweep SCENE SIG    a Task = sweep scene: SIG mid-sweep gives exit 128 + SIG and
                     one line saying to run the scene again; running it again
                     completes the sweep, and every point's data files equal the
                     uninterrupted sweep's byte for byte (summary.json in every
                     value but wall times).

  plotkill SCENE     the plot killed by a signal (GRANBATH_PYTHON = a script that
                     SIGKILLs itself, as mpirun's SIGKILL to every process of a
                     rank kills the plot it is drawing): exit 128 + 9, one line on
                     stderr (naming --resume, or saying to run a sweep's scene
                     again); summary.json "complete": false, "interrupted_during":
                     "the plot", a checkpoint; the data files equal the
                     reference's. --resume (a sweep: the scene run again) with
                     the plot working ends equal to the reference, plot included.
                     A sweep's point whose plot was killed is not complete.

With MPIRUN (docs/parallel.md), the interrupted run and the resume run under
`MPIRUN -np 2` (the reference stays serial: a shared Monte Carlo is bitwise the
serial one). Open MPI's mpirun forwards SIGINT and SIGTERM to the ranks as
SIGTERM and exits 1, so the summary says SIGTERM and any non-zero exit is
accepted; SIGKILL goes to mpirun and every rank at once (a lost machine). The
checkpoint case then also resumes a copy with one process: the ranks' shares
(checkpoint.json and checkpoint.rank-1.json) do not depend on the rank count.

The signal is sent after a delay that is a fraction of the reference's wall
time; if the run ends before it, or is stopped before anything is complete,
the delay is adjusted and the case retried (a few times), so a loaded machine
changes only how often it retries.

Usage: interrupt_test.py GRANBATH CASE SCENE [SIG [MPIRUN]]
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
# With MPIRUN, also what the rank count changes.
RANKS = re.compile(r"(time_s|seconds|per_second)$|^(threads|mpi_ranks|mpi_size)$")
# The one warning Open MPI's mpirun may print itself when ranks end on a
# signal: "[warn] Epoll MOD(1) on fd 24 failed. Old events were 6; ...".
OPEN_MPI_LIBEVENT = re.compile(r"^\[warn\] Epoll [A-Z]+\(\d+\) on fd \d+ failed\.")


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def strip_timings(node, volatile=TIMING):
    if isinstance(node, dict):
        return {k: strip_timings(v, volatile) for k, v in node.items()
                if not volatile.search(k)}
    if isinstance(node, list):
        return [strip_timings(v, volatile) for v in node]
    return node


def descendants(pid):
    """Every process below \\p pid (mpirun's ranks), from /proc."""
    children = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def kill_tree(p):
    for pid in descendants(p.pid) + [p.pid]:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def data_files(directory):
    """Every file of a run but summary.json (compared without timings)."""
    return sorted(f for f in os.listdir(directory)
                  if f != "summary.json" and not f.endswith(".tmp"))


def read(path):
    with open(path, "rb") as f:
        return f.read()


def summary(directory):
    with open(os.path.join(directory, "summary.json")) as f:
        return json.load(f)


def scene_with(scene, extra, directory):
    """SCENE with extra lines, in \\p directory (includes resolved absolutely)."""
    text = open(scene).read()
    base = os.path.dirname(os.path.abspath(scene))
    text = re.sub(r"^include\s+(\S+)",
                  lambda m: "include " + os.path.normpath(os.path.join(base, m.group(1))),
                  text, flags=re.M)
    path = os.path.join(directory, "scene.prm")
    with open(path, "w") as f:
        f.write(text + extra)
    return path


def progress_made(task, out):
    """Whether an interrupted run in \\p out had completed anything."""
    s = summary(out)
    if task == "stationary":  # nothing to make progress in
        return True
    if task == "evolve":
        rows = read(os.path.join(out, "timeseries.csv")).decode().splitlines()
        return len(rows) >= 3  # header, t = 0 and at least one output time
    mc = s if task == "monte-carlo" else s["monte_carlo"]
    return mc["batches_done"] >= 2


def check_partial(task, out, reference, sig):
    s = summary(out)
    if s.get("complete") is not False or s.get("interrupted") != sig:
        fail(f"partial summary.json: complete = {s.get('complete')}, "
             f"interrupted = {s.get('interrupted')} (want false, {sig})")
    if not os.path.exists(os.path.join(out, "checkpoint.json")):
        fail("no checkpoint.json after the interruption")
    if task == "stationary":
        # A stationary solve has no partial answer: no data file, no result.
        extra = [f for f in data_files(out) if f not in ("checkpoint.json", "parameters.prm")]
        if extra or "T_tr" in s or not s.get("interrupted_during"):
            fail(f"interrupted stationary run: files {extra}, T_tr {s.get('T_tr')}, "
                 f"interrupted_during {s.get('interrupted_during')!r} (want no data "
                 "file, no result, the phase named)")
        with open(os.path.join(out, "checkpoint.json")) as f:
            if json.load(f)["state"] is not None:
                fail("the checkpoint of an interrupted stationary run holds a state")
        return f"stopped during {s['interrupted_during']}"
    if task == "evolve":
        part = read(os.path.join(out, "timeseries.csv")).decode().splitlines()
        full = read(os.path.join(reference, "timeseries.csv")).decode().splitlines()
        # All rows: the signal came during the error estimate, after the last
        # output time (the resume then estimates again).
        if not 2 <= len(part) <= len(full) or full[:len(part)] != part:
            first = next((i for i, (a, b) in enumerate(zip(part, full)) if a != b), None)
            where = ("" if first is None else
                     f"; line {first + 1} differs:\n  partial   {part[first]}\n"
                     f"  reference {full[first]}")
            fail(f"partial timeseries.csv ({len(part)} lines) is not the first rows of "
                 f"the uninterrupted one ({len(full)} lines){where}")
        t_last = float(part[-1].split(",")[0])
        if s["t_end"] != t_last:
            fail(f"partial summary t_end = {s['t_end']}, last timeseries row t = {t_last}")
        return (f"{len(part) - 2} of {len(full) - 2} output times"
                + (" (in the error estimate)" if len(part) == len(full) else ""))
    mc = s if task == "monte-carlo" else s["monte_carlo"]
    n, total = mc["batches_done"], mc["batches"]
    if not 0 <= n <= total:
        fail(f"batches_done = {n} of {total}")
    if task == "monte-carlo":
        if not 0 < n < total:
            fail(f"batches_done = {n} of {total}: not a partial Monte Carlo")
        if n >= 2 and not (mc["T_tr_stderr"] > 0 and abs(mc["T_tr"] - s["theory"]["T_tr"])
                           < 5 * mc["T_tr_stderr"]):
            fail(f"partial T_tr = {mc['T_tr']} +- {mc['T_tr_stderr']} against "
                 f"{s['theory']['T_tr']}")
        return f"{n} of {total} batches"
    rows = s.get("comparison", {}).get("models", [])
    return f"{n} of {total} batches, rows {rows}"


def point_files(directory):
    return sorted(os.path.join(d, f) for d in os.listdir(directory)
                  if os.path.isdir(os.path.join(directory, d))
                  for f in data_files(os.path.join(directory, d)) if not f.endswith(".png"))


def sweep_case(launch, env, scene, sig, mpirun, tmp):
    """The sweep case (see the module's text)."""
    reference = os.path.join(tmp, "reference")
    start = time.time()
    r = subprocess.run([launch[-1], scene, "--output", reference], capture_output=True,
                       text=True)
    wall = time.time() - start
    if r.returncode != 0:
        fail(f"uninterrupted sweep exit {r.returncode}: {r.stderr}")
    print(f"uninterrupted: {wall:.2f} s, {len(point_files(reference))} point files")
    out = os.path.join(tmp, "interrupted")
    fraction = 0.4
    for attempt in range(6):
        shutil.rmtree(out, ignore_errors=True)
        p = subprocess.Popen(launch + [scene, "--output", out], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(fraction * wall)
        p.send_signal(sig)
        _, stderr = p.communicate()
        whole = os.path.exists(os.path.join(out, "summary.json"))
        if p.returncode == 0 or whole:  # finished before the signal
            fraction *= 0.6
            continue
        done = [d for d in os.listdir(out)
                if os.path.exists(os.path.join(out, d, "summary.json"))]
        if not done:
            fraction = min(0.9, fraction * 1.4)
            continue
        if not mpirun:  # mpirun SIGKILLs its ranks 1 s after forwarding SIGTERM
            lines = [l for l in stderr.splitlines() if l.strip()]
            if p.returncode != 128 + sig or len(lines) != 1 or \
                    "run the sweep's scene again" not in lines[0]:
                fail(f"exit {p.returncode} (want {128 + sig}), stderr {stderr!r}: want "
                     "one line saying to run the scene again")
        elif p.returncode == 0:
            fail("mpirun exit 0 after the signal")
        print(f"attempt {attempt + 1}: signal after {fraction * wall:.2f} s: "
              f"{len(done)} points complete, exit {p.returncode}")
        break
    else:
        fail("could not interrupt the sweep mid-way in 6 attempts")
    r = subprocess.run(launch + [scene, "--output", out], capture_output=True, text=True,
                       env=env)
    if r.returncode != 0:
        fail(f"the sweep run again: exit {r.returncode}: {r.stderr}")
    files = point_files(reference)
    if point_files(out) != files:
        fail(f"point files {point_files(out)} != {files}")
    for f in files:
        if read(os.path.join(out, f)) != read(os.path.join(reference, f)):
            fail(f"{f} differs from the uninterrupted sweep's")
    volatile = RANKS if mpirun else TIMING
    for d in sorted(os.listdir(reference)):
        if os.path.isdir(os.path.join(reference, d)):
            a = strip_timings(summary(os.path.join(out, d)), volatile)
            b = strip_timings(summary(os.path.join(reference, d)), volatile)
            if a != b:
                fail(f"{d}/summary.json differs in "
                     f"{[k for k in set(a) | set(b) if a.get(k) != b.get(k)]}")
    s = summary(out)["sweep"]
    if s["n_ok"] != s["n_points"] or s["n_not_recomputed"] < 1:
        fail(f"sweep summary after the rerun: {s['n_ok']} of {s['n_points']} ok, "
             f"{s['n_not_recomputed']} not recomputed")
    print(f"run again: {s['n_not_recomputed']} of {s['n_points']} points not "
          f"recomputed; {len(files)} point files and every point's summary equal")
    print("PASS")


def plot_kill_case(granbath, scene, task, tmp):
    """The plotkill case (see the module's text)."""
    reference = os.path.join(tmp, "reference")
    r = subprocess.run([granbath, scene, "--output", reference], capture_output=True,
                       text=True)
    if r.returncode != 0:
        fail(f"uninterrupted run exit {r.returncode}: {r.stderr}")
    killer = os.path.join(tmp, "python-killed")
    with open(killer, "w") as f:
        f.write("#!/bin/sh\nkill -KILL $$\n")
    os.chmod(killer, 0o755)
    out = os.path.join(tmp, "interrupted")
    r = subprocess.run([granbath, scene, "--output", out], capture_output=True, text=True,
                       env=dict(os.environ, GRANBATH_PYTHON=killer))
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    want = "run the sweep's scene again" if task == "sweep" else "--resume " + out
    if r.returncode != 128 + signal.SIGKILL or len(lines) != 1 or want not in lines[0]:
        fail(f"plot killed: exit {r.returncode} (want {128 + signal.SIGKILL}), stderr "
             f"{r.stderr!r} (want one line with {want!r})")
    killed = out
    if task == "sweep":  # the first point's plot was killed
        killed = os.path.join(out, sorted(d for d in os.listdir(reference)
                                          if os.path.isdir(os.path.join(reference, d)))[0])
    s = summary(killed)
    if s.get("complete") is not False or s.get("interrupted_during") != "the plot" or \
            s.get("interrupted") != "signal 9" or \
            not os.path.exists(os.path.join(killed, "checkpoint.json")):
        fail(f"{killed}: complete = {s.get('complete')}, interrupted = "
             f"{s.get('interrupted')!r} during {s.get('interrupted_during')!r}, "
             f"checkpoint.json {os.path.exists(os.path.join(killed, 'checkpoint.json'))}"
             " (want false, 'signal 9' during 'the plot', a checkpoint)")
    ref_dir = os.path.join(reference, os.path.relpath(killed, out))
    for f in data_files(killed):
        if f.endswith(".png"):
            fail(f"{f} left behind by the killed plot")
        if f != "checkpoint.json" and read(os.path.join(killed, f)) != \
                read(os.path.join(ref_dir, f)):
            fail(f"{f} of the run whose plot was killed differs from the reference's")
    print(f"plot killed: exit 137, {killed} incomplete with its data files and a "
          "checkpoint")
    again = [granbath, scene, "--output", out] if task == "sweep" else \
        [granbath, "--resume", out]
    r = subprocess.run(again, capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"{' '.join(again[1:])}: exit {r.returncode}: {r.stderr}")
    # A sweep: its points (its own tables hold the points' wall times).
    dirs = [os.path.join(out, d) for d in sorted(os.listdir(reference))
            if os.path.isdir(os.path.join(reference, d))] if task == "sweep" else [out]
    for d in dirs:
        ref_dir = os.path.join(reference, os.path.relpath(d, out))
        if data_files(d) != data_files(ref_dir):
            fail(f"{d}: files {data_files(d)} != {data_files(ref_dir)}")
        for f in data_files(d):
            if not f.endswith(".png") and read(os.path.join(d, f)) != \
                    read(os.path.join(ref_dir, f)):
                fail(f"{d}/{f} differs from the uninterrupted run's")
        a, b = strip_timings(summary(d)), strip_timings(summary(ref_dir))
        if a != b:
            fail(f"{d}/summary.json differs in "
                 f"{[k for k in set(a) | set(b) if a.get(k) != b.get(k)]}")
    print(f"run again: {len(dirs)} directories equal to the reference, plots drawn")
    print("PASS")


def main():
    granbath, case, scene = sys.argv[1:4]
    sig_name = sys.argv[4] if len(sys.argv) > 4 else "INT"
    sig = {"INT": signal.SIGINT, "TERM": signal.SIGTERM, "KILL": signal.SIGKILL}[sig_name]
    mpirun = sys.argv[5] if len(sys.argv) > 5 else None
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    launch = [mpirun, "-np", "2", "--oversubscribe", granbath] if mpirun else [granbath]
    # What the summary says: mpirun forwards SIGINT and SIGTERM as SIGTERM.
    reported = "TERM" if mpirun else sig_name
    with tempfile.TemporaryDirectory() as tmp:
        task = re.search(r"^set Task\s*=\s*(\S+)", open(scene).read(), re.M).group(1)
        if case == "sweep":
            return sweep_case(launch, env, scene, sig, mpirun, tmp)
        if case == "plotkill":
            return plot_kill_case(granbath, scene, task, tmp)
        if case == "checkpoint":
            scene = scene_with(scene, "\nsubsection Output\n  set Checkpoint interval "
                               "= 0.01\nend\n", tmp)
        reference = os.path.join(tmp, "reference")
        start = time.time()
        r = subprocess.run([granbath, scene, "--output", reference],
                           capture_output=True, text=True)
        wall = time.time() - start
        if r.returncode != 0:
            fail(f"uninterrupted run exit {r.returncode}: {r.stderr}")
        if os.path.exists(os.path.join(reference, "checkpoint.json")):
            fail("a complete run left checkpoint.json behind")
        print(f"uninterrupted: {wall:.2f} s")

        out = os.path.join(tmp, "interrupted")
        fraction = 0.5
        # "# interrupt in stage: N" (a staged evolve): the checkpoint case
        # retries later until the checkpoint is of stage N.
        m = re.search(r"^# interrupt in stage: (\d+)", open(scene).read(), re.M)
        want_stage = int(m.group(1)) if m else None
        if want_stage is not None:
            fraction = 0.8
        for attempt in range(6):
            shutil.rmtree(out, ignore_errors=True)
            p = subprocess.Popen(launch + [scene, "--output", out], env=env,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            time.sleep(fraction * wall)
            if case == "checkpoint":
                kill_tree(p)
            else:
                p.send_signal(sig)
            stdout, stderr = p.communicate()
            # Finished before the signal (mpirun exits 1 after a signal even
            # when the ranks had completed the run).
            if p.returncode == 0 or (mpirun and p.returncode > 0 and os.path.exists(
                    os.path.join(out, "summary.json")) and summary(out).get("complete")):
                fraction *= 0.6
                continue
            if case == "checkpoint":
                if p.returncode != -signal.SIGKILL:
                    fail(f"exit {p.returncode} after SIGKILL")
                if os.path.exists(os.path.join(out, "checkpoint.json")):
                    if want_stage is None:
                        break
                    with open(os.path.join(out, "checkpoint.json")) as f:
                        stage = len(json.load(f)["state"]["staged"]["stages"])
                    print(f"attempt {attempt + 1}: SIGKILL after {fraction * wall:.2f} s: "
                          f"checkpoint in stage {stage}")
                    if stage == want_stage:
                        break
                    fraction = min(0.95, fraction + 0.5 * (1 - fraction))
                    continue
                fraction = min(0.9, fraction * 1.4)
                continue
            if p.returncode != 128 + sig and not (mpirun and p.returncode > 0):
                fail(f"exit status {p.returncode} after SIG{sig_name}, want {128 + sig}: "
                     f"{stderr}")
            lines = [l for l in stderr.splitlines() if l.strip()]
            if mpirun:
                # Open MPI's own libevent sometimes warns while mpirun tears
                # down the I/O forwarding of ranks that ended on a signal
                # (open-mpi/ompi issues 2004 and 5520, a known race in mpirun,
                # not in granbath; docs/parallel.md). It is counted, not
                # asserted away: every other line must still be ours.
                libevent = [l for l in lines if OPEN_MPI_LIBEVENT.match(l)]
                if libevent:
                    print(f"attempt {attempt + 1}: {len(libevent)} libevent line(s) "
                          f"from mpirun ignored: {libevent[0]!r}")
                lines = [l for l in lines if not OPEN_MPI_LIBEVENT.match(l)]
            if len(lines) != 1 or "--resume " + out not in lines[0]:
                fail(f"want one line on stderr naming --resume {out}, got: {stderr!r}")
            if progress_made(task, out):
                print(f"attempt {attempt + 1}: signal after {fraction * wall:.2f} s: "
                      + check_partial(task, out, reference, "SIG" + reported))
                break
            fraction = min(0.9, fraction * 1.4)
        else:
            fail("could not interrupt the run mid-way in 6 attempts")

        resumes = [(launch, out)]
        if mpirun and case == "checkpoint":
            shares = sorted(f for f in os.listdir(out) if f.startswith("checkpoint"))
            print(f"timer checkpoints of the 2 ranks: {shares}")
            shutil.copytree(out, out + "-serial")
            resumes.append(([granbath], out + "-serial"))
        for command, directory in resumes:
            r = subprocess.run(command + ["--resume", directory], capture_output=True,
                               text=True, env=env)
            if r.returncode != 0:
                fail(f"--resume exit {r.returncode}: {r.stderr}")
            left = [f for f in os.listdir(directory) if f.startswith("checkpoint")]
            if left:
                fail(f"the resumed run left {left} behind")
            if data_files(directory) != data_files(reference):
                fail(f"files {data_files(directory)} != {data_files(reference)}")
            for f in data_files(reference):
                if read(os.path.join(directory, f)) != read(os.path.join(reference, f)):
                    fail(f"{f} differs from the uninterrupted run's")
            volatile = RANKS if mpirun else TIMING
            a = strip_timings(summary(directory), volatile)
            b = strip_timings(summary(reference), volatile)
            if a != b:
                diff = [k for k in set(a) | set(b) if a.get(k) != b.get(k)]
                fail(f"summary.json differs from the uninterrupted run's in {diff}")
            print(f"resumed ({len(command) > 1 and '2 ranks' or '1 process'}): "
                  f"{len(data_files(directory))} files and summary.json equal")

        for directory, pattern in ((out, "complete"), (tmp, "no checkpoint.json")):
            r = subprocess.run(launch + ["--resume", directory], capture_output=True,
                               text=True, env=env)
            # mpirun adds its own block on a rank's non-zero exit: granbath's
            # lines are the ones asserted.
            lines = [l for l in r.stderr.splitlines()
                     if l.strip() and (not mpirun or l.startswith("granbath"))]
            if r.returncode != 1 or len(lines) != 1 or pattern not in lines[0]:
                fail(f"--resume {directory}: exit {r.returncode}, {r.stderr!r}; want "
                     f"one line with '{pattern}', exit 1")
        print("resuming a complete run or a foreign directory: one-line errors")
    print("PASS")


if __name__ == "__main__":
    main()
