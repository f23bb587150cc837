#!/usr/bin/python3
"""sweep.png of a Task = sweep run: each of Sweep/Plot quantities against the
swept parameter (docs/sweeps.md).

One panel per plot quantity; keys joined by '&' share a panel. With a second
swept parameter, one series per value of it. Error bars where the summary has
the quantity's error bar (X_stderr, X_stderr.i for element i of an array, or
the sibling stderr/error of a compare row's X.value), and the Langevin theory
(theory.<name> of the same points, e.g. theory.T_tr for T_tr or for
comparison.T_tr.boltzmann.value) as a line: from sweep_theory.csv when the
sweep wrote one (Sweep/Theory curve), with an inset over the curve's whole
range when that reaches beyond the swept values, else through the points. A
log range, or positive values spanning two decades or more, gets a log axis
(x or y). Failed points are left out. granbath runs this with
/usr/bin/python3 after every sweep; a failure here only costs the plot.

Usage: plot_sweep.py SWEEP.json OUT.png
"""
import csv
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
    if q.endswith(".value"):  # a compare row: monte_carlo.stderr, <model>.error
        for sibling in ("stderr", "error"):
            if q[:-len("value")] + sibling in columns:
                return q[:-len("value")] + sibling
    return None


def theory_key(q, columns):
    """theory.<q>, or theory.<q without its leading blocks> (monte_carlo.T_tr),
    or theory.<one of its parts> (comparison.D_tr.boltzmann.value)."""
    if q.startswith("theory."):
        return None
    parts = q.split(".")
    for i in range(len(parts)):
        key = "theory." + ".".join(parts[i:])
        if not parts[i].isdigit() and key in columns:
            return key
    for part in parts:
        if "theory." + part in columns:
            return "theory." + part
    return None


def theory_curve(sweep, sweep_path):
    """sweep_theory.csv as {column: [values]} (Sweep/Theory curve), or None."""
    info = sweep.get("theory_curve")
    if not info:
        return None
    path = os.path.join(os.path.dirname(os.path.abspath(sweep_path)), info["file"])
    if not os.path.isfile(path):
        return None
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    table = {name: [] for name in rows[0]}
    for row in rows[1:]:
        for name, x in zip(rows[0], row):
            table[name].append(x)
    return table


def curve_line(curve, path, theory, second=None, value=None):
    """(x, y) of the theory curve's column \p theory, at Parameter 2 = value."""
    if curve is None or theory not in curve:
        return None
    xs, ys = [], []
    for i, x in enumerate(curve[path]):
        if second is not None and not _same_text(curve[second["path"]][i], value):
            continue
        if curve[theory][i] != "":
            xs.append(float(x))
            ys.append(float(curve[theory][i]))
    return (xs, ys) if xs else None


def _same_text(a, b):
    try:
        return float(a) == float(b)
    except ValueError:
        return a == b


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
    panels = [[k.strip() for k in q.split("&") if k.strip() in columns]
              for q in sweep["plot_quantities"]]
    panels = [p for p in panels if p]
    if not panels:
        print("plot_sweep.py: none of the plot quantities is a column of the sweep")
        return 4
    first = sweep["parameters"][0]
    second = sweep["parameters"][1] if len(sweep["parameters"]) > 1 else None
    numeric = all(number(r[first["path"]]) is not None for r in sweep["points"])
    categories = first["values"]
    curve = theory_curve(sweep, sys.argv[1]) if numeric else None

    def x_of(r):
        v = r[first["path"]]
        if numeric:
            return v
        return next(i for i, c in enumerate(categories) if _same(v, c))

    series = [None] if second is None else second["values"]
    markers = "osD^v<>"

    fig, axes = plt.subplots(len(panels), 1, figsize=(6.4, 4.2 * len(panels)),
                             squeeze=False)
    for ax, keys in zip(axes[:, 0], panels):
        theory = next((t for t in (theory_key(q, columns) for q in keys) if t), None)
        drawn, n_drawn = [], 0
        for j, q in enumerate(keys):
            err = error_key(q, columns)
            for k, s in enumerate(series):
                pts = rows if s is None else [r for r in rows if _same(r[second["path"]], s)]
                pts = [r for r in pts if number(r.get(q)) is not None]
                pts.sort(key=x_of)
                if not pts:
                    continue
                colour = f"C{n_drawn % 10}"
                n_drawn += 1
                label = q if s is None else f"{q}, {second['path']} = {s}"
                xs = [x_of(r) for r in pts]
                ys = [r[q] for r in pts]
                es = [number(r.get(err)) or 0.0 for r in pts] if err else None
                ax.errorbar(xs, ys, yerr=es, fmt=markers[j % len(markers)], color=colour,
                            capsize=3, markersize=4, mfc="none" if j else colour,
                            label=label + (f" (error bars: {err})" if err else ""))
        if theory:
            for k, s in enumerate(series):
                line = curve_line(curve, first["path"], theory, second, s)
                if line is None:
                    pts = rows if s is None else [r for r in rows if _same(r[second["path"]], s)]
                    tp = sorted((r for r in pts if number(r.get(theory)) is not None), key=x_of)
                    line = ([x_of(r) for r in tp], [r[theory] for r in tp])
                if not line[0] or line in drawn:  # the same theory for several series: once
                    continue
                ax.plot(*line, "-", color="k" if not drawn else f"C{k % 10}", linewidth=1,
                        label=(f"Langevin theory ({theory})" if not drawn
                               else f"Langevin theory, {second['path']} = {s}"), zorder=1)
                drawn.append(line)
        ax.set_ylabel(keys[0] if len(keys) == 1 else
                      (theory[len("theory."):] if theory else keys[0]))
        ax.set_xlabel(first["path"])
        if numeric and (first["scale"] == "log" or wide([x_of(r) for r in rows])):
            ax.set_xscale("log")
        if wide([r[q] for q in keys for r in rows if number(r.get(q)) is not None]):
            ax.set_yscale("log")
        if not numeric:
            ax.set_xticks(range(len(categories)))
            ax.set_xticklabels(categories)
        ax.grid(True, alpha=0.3)
        legend = "best"
        if curve is not None and drawn and numeric:
            swept = [number(x_of(r)) for r in rows]
            lo, hi = min(swept), max(swept)
            full = (min(min(line[0]) for line in drawn), max(max(line[0]) for line in drawn))
            log = ax.get_xscale() == "log"
            pad = (hi / lo) ** 0.08 if log and lo > 0 else (hi - lo) * 0.08
            view = (lo / pad, hi * pad) if log and lo > 0 else (lo - pad, hi + pad)
            if full[0] < view[0] or full[1] > view[1]:
                # The curve reaches beyond the swept values: the main panel
                # shows the points, an inset the theory over its whole range.
                ax.set_xlim(*view)
                inside = [y for line in drawn for x, y in zip(*line) if view[0] <= x <= view[1]]
                ys = inside + [r[q] for q in keys for r in rows if number(r.get(q)) is not None]
                span = max(ys) - min(ys)
                ax.set_ylim(min(ys) - 0.08 * span, max(ys) + 0.6 * span)
                inset = ax.inset_axes([0.06, 0.56, 0.4, 0.4])
                legend = "lower right"
                for line in drawn:
                    inset.plot(*line, "k-", linewidth=1)
                inset.axvspan(lo, hi, color="C0", alpha=0.15)
                if log:
                    inset.set_xscale("log")
                for j, q in enumerate(keys):
                    pts = sorted((r for r in rows if number(r.get(q)) is not None), key=x_of)
                    inset.plot([x_of(r) for r in pts], [r[q] for r in pts],
                               markers[j % len(markers)], color=f"C{j % 10}", markersize=2)
                inset.tick_params(labelsize=6)
                inset.set_xlabel(f"theory over {sweep['theory_curve']['first']} .. "
                                 f"{sweep['theory_curve']['last']} (shaded: swept)",
                                 fontsize=6, labelpad=1)
        ax.legend(fontsize=6, loc=legend)
    axes[0, 0].set_title(f"{sweep['base_task']} sweep of {os.path.basename(sweep['scene'])}",
                         fontsize=9)
    fig.tight_layout()
    out = sys.argv[2]
    fig.savefig(out + ".tmp", format="png", dpi=110)
    os.replace(out + ".tmp", out)
    return 0


def wide(values):
    """Positive values spanning two decades or more: drawn on a log axis."""
    values = [v for v in values if number(v) is not None]
    return bool(values) and min(values) > 0 and max(values) >= 100 * min(values)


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
