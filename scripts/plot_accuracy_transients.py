"""Plot the transient work-precision study (scripts/accuracy_transients.sh):
L2 error at one relaxation time against wall time, one panel per start.
Usage: plot_accuracy_transients.py STUDY.csv OUT.png"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
# CPU time of the solve (std::clock): on a shared machine far steadier than
# the wall time, which the CSV also holds.
TIME = "cpu_s"
# The fplanck-style second-order finite differences, hot offset start,
# measured on this machine by the author (docs/accuracy.md).
fplanck = [(1.9, 8e-5), (5.2, 4.5e-5)]

fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
for ax, start, title in zip(
    axes,
    ["hot", "far"],
    ["hot offset start (T = 1, V = (0.1, 0.05))", "far start (T = 0.1, V = (0.3, 0))"],
):
    mine = [r for r in rows if r["start"] == start]
    # Time integrators on one mesh (Q5, 0.75 cells per thermal speed).
    for order, marker in zip(["2", "3", "4", "5"], "os^D"):
        pts = [
            r
            for r in mine
            if r["method"] == "implicit" and r["order"] == order and r["degree"] == "5"
            and r["cells"] == "0.75"
        ]
        ax.loglog(
            [float(r[TIME]) for r in pts],
            [float(r["L2"]) for r in pts],
            marker=marker,
            ls="-",
            label=f"DIRK {order}, Q5 0.75 cells, rtol 1e-4, 1e-6, 1e-8",
        )
    pts = [r for r in mine if r["method"] == "explicit"]
    ax.loglog(
        [float(r[TIME]) for r in pts],
        [float(r["L2"]) for r in pts],
        marker="x",
        ls="--",
        color="k",
        label="ERK 5 (explicit), Q5 0.75 cells, rtol 1e-6",
    )
    # Element degrees at rtol 1e-8 (DIRK 5), cells 0.5, 1, 2 per thermal speed.
    for degree in ["1", "2", "3", "4", "5", "6"]:
        pts = [
            r
            for r in mine
            if r["method"] == "implicit"
            and r["order"] == "5"
            and r["rtol"] == "1e-08"
            and r["degree"] == degree
        ]
        pts.sort(key=lambda r: float(r["cells"]))
        ax.loglog(
            [float(r[TIME]) for r in pts],
            [float(r["L2"]) for r in pts],
            marker=".",
            ls=":",
            label=f"Q{degree}, 0.5-2 cells/thermal speed, DIRK 5 rtol 1e-8",
        )
    if start == "hot":
        ax.loglog(*zip(*fplanck), "r*", ms=12, ls="none", label="fplanck-style FD (issue)")
    ax.set_title(title)
    ax.set_xlabel("CPU time [s] (mesh, assembly, integration, diagnostics)")
    ax.grid(True, which="both", alpha=0.3)
axes[0].set_ylabel("L2 error at t = 1 relaxation time (scaled units)")
axes[1].legend(fontsize=7, loc="upper right")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
