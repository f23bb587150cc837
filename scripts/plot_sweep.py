#!/usr/bin/python3
"""sweep.png of a Task = sweep run: each of Sweep/Plot quantities against the
swept parameter (docs/sweeps.md).

One panel per quantity; with a second swept parameter, one series per value of
it. Error bars where the summary has the quantity's error bar (X_stderr, or
X_stderr.i for element i of an array), and the Langevin theory (theory.<name>
of the same points, e.g. theory.T_tr for T_tr) as a line. A log range gets a
log axis. Failed points are left out. granbath runs this with /usr/bin/python3
after every sweep; a failure here only costs the plot.

Usage: plot_sweep.py SWEEP.json OUT.png
"""
import json
import os
import re
import sys


def number(x):
    return x if isinstance(x, (int, float)) and not isinstance(x, bool) else None


def error_key(q, columns):
    if q + "_stderr" in columns:
        return q + "_stderr"
    m = re.match(r"(.*)\.(\d+)$", q)
    if m and f"{m.group(1)}_stderr.{m.group(2)}" in columns:
        return f"{m.group(1)}_stderr.{m.group(2)}"
    return None


def theory_key(q, columns):
    """theory.<q>, or theory.<q without its leading blocks> (monte_carlo.T_tr)."""
    if q.startswith("theory."):
        return None
    parts = q.split(".")
    for i in range(len(parts)):
        key = "theory." + ".".join(parts[i:])
        if not parts[i].isdigit() and key in columns:
            return key
    return None


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"plot_sweep.py: matplotlib is not available ({e}); "
              "install python3-matplotlib")
        return 3
    with open(sys.argv[1]) as f:
        sweep = json.load(f)
    columns = sweep["columns"]
    rows = [r for r in sweep["points"] if r["status"] == "ok"]
    quantities = [q for q in sweep["plot_quantities"] if q in columns]
    if not quantities:
        print("plot_sweep.py: none of the plot quantities is a column of the sweep")
        return 4
    first = sweep["parameters"][0]
    second = sweep["parameters"][1] if len(sweep["parameters"]) > 1 else None
    numeric = all(number(r[first["path"]]) is not None for r in sweep["points"])
    categories = first["values"]

    def x_of(r):
        v = r[first["path"]]
        if numeric:
            return v
        return next(i for i, c in enumerate(categories) if _same(v, c))

    series = [None] if second is None else second["values"]

    fig, axes = plt.subplots(len(quantities), 1, figsize=(6.4, 3.2 * len(quantities)),
                             squeeze=False)
    for ax, q in zip(axes[:, 0], quantities):
        err, theory = error_key(q, columns), theory_key(q, columns)
        drawn = []
        for k, s in enumerate(series):
            pts = rows if s is None else [r for r in rows if _same(r[second["path"]], s)]
            pts = [r for r in pts if number(r.get(q)) is not None]
            pts.sort(key=x_of)
            if not pts:
                continue
            colour = f"C{k % 10}"
            label = q if s is None else f"{q}, {second['path']} = {s}"
            xs = [x_of(r) for r in pts]
            ys = [r[q] for r in pts]
            es = [number(r.get(err)) or 0.0 for r in pts] if err else None
            ax.errorbar(xs, ys, yerr=es, fmt="o", color=colour, capsize=3,
                        markersize=4, label=label + (" (error bars: 1 stderr)" if err else ""))
            if theory:
                tp = [r for r in pts if number(r.get(theory)) is not None]
                line = ([x_of(r) for r in tp], [r[theory] for r in tp])
                if line in drawn:  # the same theory for several series: once
                    continue
                ax.plot(*line, "-", color="k" if s is None or not drawn else colour,
                        linewidth=1, label=f"Langevin theory ({theory})" if not drawn
                        else f"Langevin theory, {second['path']} = {s}")
                drawn.append(line)
        ax.set_ylabel(q)
        ax.set_xlabel(first["path"])
        if first["scale"] == "log" and numeric:
            ax.set_xscale("log")
        if not numeric:
            ax.set_xticks(range(len(categories)))
            ax.set_xticklabels(categories)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axes[0, 0].set_title(f"{sweep['base_task']} sweep of {os.path.basename(sweep['scene'])}",
                         fontsize=9)
    fig.tight_layout()
    out = sys.argv[2]
    fig.savefig(out + ".tmp", format="png", dpi=110)
    os.replace(out + ".tmp", out)
    return 0


def _same(value, text):
    """Whether a row's value of the second parameter is the swept value text."""
    if isinstance(value, str):
        return value == text
    try:
        return float(text) == value
    except ValueError:
        return False


if __name__ == "__main__":
    sys.exit(main())
