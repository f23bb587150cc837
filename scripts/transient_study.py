#!/usr/bin/python3
"""docs/figures/accuracy_transients.png and the tables of docs/accuracy.md
("Transients") from the runs of scripts/transient_study.sh.

Each run is a Task = convergence directory with work_precision.json; the
error is L2_P (the L2 distance of P to the exact Ornstein-Uhlenbeck transient
after one relaxation time). One panel per start (hot offset, far), one curve
per ladder (DIRK orders 2-5 and explicit 3, 5 over the tolerance; element
degrees 1-6).

Usage: transient_study.py OUT_DIR FIGURE.png
"""
import glob
import json
import os
import sys


def load(out):
    runs = {}
    for path in sorted(glob.glob(os.path.join(out, "*", "work_precision.json"))):
        name = os.path.basename(os.path.dirname(path))
        with open(path) as f:
            runs[name] = json.load(f)
    return runs


def label(name):
    kind = name.split("_", 1)[1]
    if kind.startswith("dirk"):
        return f"DIRK {kind[4:]} (tolerance)"
    if kind.startswith("erk"):
        return f"explicit {kind[3:]} (tolerance)"
    return "degree 1-6 (DIRK 5, 1e-8)"


def main():
    if len(sys.argv) != 3:
        print("usage: transient_study.py OUT_DIR FIGURE.png", file=sys.stderr)
        return 2
    runs = load(sys.argv[1])
    if not runs:
        print(f"transient_study.py: no work_precision.json under {sys.argv[1]}", file=sys.stderr)
        return 1
    for name, table in runs.items():
        print(f"\n{name} ({label(name)}; reference of L2_P: "
              f"{table['reference'].get('L2_P', {}).get('kind', '?')})")
        print("| value | dofs | steps | wall [s] | L2_P error | T_tr error |")
        print("|---|---|---|---|---|---|")
        for r in table["rungs"]:
            def fmt(key):
                v = r.get(key)
                return "" if v is None else f"{v:.2e}"
            print(f"| {r['value']} | {r.get('n_dofs', '')} | {r.get('steps', '')} | "
                  f"{r['wall_time_s']:.2f} | {fmt('L2_P_error')} | {fmt('T_tr_error')} |")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for ax, start, title in zip(axes, ("hot", "far"),
                                ("hot offset (T0 = 1, V0 = (0.1, 0.05))",
                                 "far from equilibrium (T0 = 20)")):
        for name, table in runs.items():
            if not name.startswith(start + "_"):
                continue
            pts = [(r["wall_time_s"], r["L2_P_error"]) for r in table["rungs"]
                   if r.get("L2_P_error")]
            if not pts:
                continue
            t, e = zip(*pts)
            style = "s-" if "degree" in name else ("^--" if "erk" in name else "o-")
            ax.loglog(t, e, style, label=label(name), ms=4)
        ax.set_title(f"M = 100, {title}, t = 1 relaxation time", fontsize=9)
        ax.set_xlabel("wall time [s]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("L2 error of P against the exact transient")
    for ax in axes:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)
    print(f"\nwrote {sys.argv[2]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
