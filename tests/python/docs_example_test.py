#!/usr/bin/python3
"""docs/python.md's worked example, run as the reader runs it: its code block
executed from a directory that holds the repository's parameters/ and the
build's python/ as build/python, then the physics it shows checked: the
heavy intruder's C(t) decays at the Langevin rate Gamma/M, the light one's
measurably more slowly (the paper's Fig. 1), and the figure is drawn.

Usage: docs_example_test.py ROOT BUILD_DIR
"""
import os
import re
import sys
import tempfile

import numpy as np


def main(root, build):
    text = open(os.path.join(root, "docs", "python.md")).read()
    section = text[text.index("## Worked example"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    with tempfile.TemporaryDirectory() as d:
        os.symlink(os.path.join(root, "parameters"), os.path.join(d, "parameters"))
        os.makedirs(os.path.join(d, "build"))
        os.symlink(os.path.join(build, "python"), os.path.join(d, "build", "python"))
        os.chdir(d)
        namespace = {}
        exec(compile(code, "docs/python.md", "exec"), namespace)
        assert os.path.getsize("fig1_correlation.png") > 10000
    results = namespace["results"]
    assert sorted(results) == [2, 5, 25, 100]
    # C(t)/C(0) at the lag nearest t = tau against the Langevin exp(-t/tau).
    deviation = {}
    for M, r in results.items():
        t, C, err = r.correlation()
        x = t / r["theory"]["relaxation_time"]
        k = int(np.argmin(np.abs(x - 1)))
        deviation[M] = C[k] / C[0] / np.exp(-x[k]) - 1
        print(f"M = {M}: C(tau)/C(0) = {C[k] / C[0]:.4f} +- {err[k] / C[0]:.1e}, "
              f"{100 * deviation[M]:+.2f}% from exp(-t/tau)")
    # Fig. 1's message: the Langevin theory holds for the heavy intruder (to
    # its 1/M corrections) and fails for the light one, whose C(t) decays
    # more slowly; the gap closes as M grows.
    assert abs(deviation[100]) < 0.01, deviation
    assert deviation[2] > 0.1, deviation
    assert deviation[2] > deviation[5] > deviation[25] > deviation[100], deviation
    print("docs example: ok")


if __name__ == "__main__":
    main(os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]))
