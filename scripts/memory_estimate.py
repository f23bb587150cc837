#!/usr/bin/python3
"""The resource guard's memory estimate against measured peak RSS
(docs/stability.md, "Resource guards").

Runs granbath on each scene (one fresh process each, so ru_maxrss from
os.wait4 is that run's peak resident memory) and prints the estimate the run
recorded (summary.json memory_estimate_bytes; the Monte Carlo's from the same
formula, printed by --validate with a tiny budget), the peak RSS and their
ratio. The process's own baseline (executable and libraries, measured on
--validate) is printed too: the estimate counts only what the problem
allocates.

Usage: scripts/memory_estimate.py GRANBATH SCENE.prm [KEY=VALUE ...] [-- SCENE ...]
  e.g. scripts/memory_estimate.py build/bin/granbath \\
       parameters/paper/fig1_M5_langevin.prm -- parameters/paper/fig1_M2_boltzmann.prm
Extra 'Subsection/Entry=value' settings after a scene are written into a copy.
"""
import json
import os
import re
import subprocess
import sys
import tempfile


def run(granbath, args):
    """Exit status and peak RSS in bytes of one granbath process."""
    p = subprocess.Popen([granbath] + args, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(p.pid, 0)
    stderr = p.stderr.read()
    return os.waitstatus_to_exitcode(status), usage.ru_maxrss * 1024, stderr


def scene_copy(scene, settings, directory):
    text = open(scene).read()
    base = os.path.dirname(os.path.abspath(scene))
    text = re.sub(r"^include\s+(\S+)",
                  lambda m: "include " + os.path.normpath(os.path.join(base, m.group(1))),
                  text, flags=re.M)
    for s in settings:
        path, value = s.split("=", 1)
        *sections, entry = path.split("/")
        block = "".join(f"subsection {x}\n" for x in sections) + f"set {entry} = {value}\n"
        text += "\n" + block + "end\n" * len(sections)
    path = os.path.join(directory, f"scene{len(os.listdir(directory))}.prm")
    with open(path, "w") as f:
        f.write(text)
    return path


def main():
    granbath = sys.argv[1]
    groups, current = [], []
    for a in sys.argv[2:]:
        if a == "--":
            groups.append(current)
            current = []
        else:
            current.append(a)
    groups.append(current)
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'scene':48s} {'dofs':>9s} {'estimate':>10s} {'peak RSS':>10s} "
              f"{'baseline':>10s} {'ratio':>6s}")
        for group in groups:
            scene = scene_copy(group[0], group[1:], tmp)
            _, baseline, _ = run(granbath, ["--validate", scene])
            out = os.path.join(tmp, "out")
            status, rss, stderr = run(granbath, [scene, "--output", out])
            if status != 0:
                print(f"{group[0]}: exit {status}: {stderr.strip()}")
                continue
            summary = json.load(open(os.path.join(out, "summary.json")))
            estimate = summary.get("memory_estimate_bytes")
            if estimate is None:  # the Monte Carlo: the guard's message has it
                probe = scene_copy(group[0], group[1:] + ["Resources/Memory budget=1e-9"],
                                   tmp)
                _, _, message = run(granbath, ["--validate", probe])
                m = re.search(r"would need about ([0-9.e+-]+) GB", message)
                estimate = float(m.group(1)) * 1e9 if m else float("nan")
            name = os.path.basename(group[0]) + (" " + " ".join(group[1:]) if group[1:]
                                                  else "")
            print(f"{name[:48]:48s} {summary.get('n_dofs', 0):9d} {estimate / 1e6:8.1f}MB "
                  f"{rss / 1e6:8.1f}MB {baseline / 1e6:8.1f}MB "
                  f"{estimate / max(1.0, rss - baseline):6.2f}")
            subprocess.run(["rm", "-rf", out])


if __name__ == "__main__":
    main()
