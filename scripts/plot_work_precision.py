#!/usr/bin/python3
"""work_precision.png from work_precision.json (Task = convergence).

Error of each quantity against wall time, log-log, one curve per quantity;
for the Monte Carlo also its standard error (dashed). Rungs without an error
(the finest rung when it is its own reference) are left out, and so are
quantities whose errors are all at round-off (below 1e-13).

Usage: plot_work_precision.py work_precision.json work_precision.png
Exits 1 with one line on stderr if matplotlib is missing (the task then warns).
"""
import json
import sys


def main():
    if len(sys.argv) != 3:
        print("usage: plot_work_precision.py work_precision.json OUT.png", file=sys.stderr)
        return 2
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"matplotlib is not available ({e})", file=sys.stderr)
        return 1
    with open(sys.argv[1]) as f:
        table = json.load(f)
    rungs = table["rungs"]
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    plotted = 0
    for q in table["quantities"]:
        ref = table["reference"][q]["kind"]
        pts = [(r["wall_time_s"], r[q + "_error"]) for r in rungs
               if r.get(q + "_error") is not None and r[q + "_error"] > 0]
        # Errors at round-off everywhere (a mean that is zero by symmetry)
        # carry no information about the discretisation.
        if pts and max(e for _, e in pts) > 1e-13:
            t, e = zip(*pts)
            line, = ax.loglog(t, e, "o-", label=f"{q} (vs {ref})")
            plotted += 1
            if q + "_stderr" in rungs[0]:
                s = [(r["wall_time_s"], r[q + "_stderr"]) for r in rungs
                     if r.get(q + "_stderr") is not None and r[q + "_stderr"] > 0]
                if s:
                    ts, es = zip(*s)
                    ax.loglog(ts, es, "--", color=line.get_color(), alpha=0.6,
                              label=f"{q} standard error")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("|error|")
    what = table["base_task"] + ("" if table["base_task"] == "monte-carlo"
                                 else " " + table["gas_model"])
    ax.set_title(f"{what}: ladder over {table['entry']}", fontsize=10)
    if plotted:
        ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
