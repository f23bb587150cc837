#!/usr/bin/python3
"""Figures and tables of docs/accuracy.md from scripts/accuracy_study.sh's runs.

Part 1 ("Methods at M = 5 and M = 100"): for T_tr, a2 and D_tr one figure
(docs/figures/accuracy_methods_<q>.png, panels M = 5 and M = 100): the error of
FE langevin, FE kramers-moyal, FE boltzmann and the Monte Carlo against the
exact process, taken as FE boltzmann at its finest rung; the boltzmann
reference is checked against the Monte Carlo's finest rung (z in units of the
Monte Carlo standard error). Boltzmann's finest rung is the reference itself
and is left out; the uncertainty of the reference (its change from the rung
before) is the dotted line. Where a directory NAME.repeatK exists, the minimum
wall time per rung over the repeats is used.

Part 3 ("Stationary solves"): error against wall time and dofs of each gas
model's stationary solve (accuracy_stationary.png), each against its own
exact answer or extrapolated limit (work_precision.json's reference).

Usage: accuracy_study.py OUT FIGURES_DIR
"""
import glob
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

METHODS = [("langevin", "FE langevin"), ("kramers_moyal", "FE kramers-moyal"),
           ("boltzmann", "FE boltzmann"), ("monte_carlo", "Monte Carlo")]
QUANTITIES = ["T_tr", "a2", "D_tr"]


def load(out, name):
    with open(os.path.join(out, name, "work_precision.json")) as f:
        table = json.load(f)
    for rep in sorted(glob.glob(os.path.join(out, name + ".repeat*"))):
        with open(os.path.join(rep, "work_precision.json")) as f:
            other = json.load(f)
        for a, b in zip(table["rungs"], other["rungs"]):
            a["wall_time_s"] = min(a["wall_time_s"], b["wall_time_s"])
    return table


def fmt(x, digits=3):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"


def time_to(rungs, q, ref, eps, mc):
    """Wall time of the first rung whose error is <= eps; for the Monte Carlo
    the first rung whose standard error is <= eps, else the 1/sqrt(time) law
    extrapolated from the last rung, t = t_last (s_last/eps)^2 (flagged)."""
    if mc:
        for r in rungs:
            if r[q + "_stderr"] <= eps:
                return r["wall_time_s"], False
        last = rungs[-1]
        return last["wall_time_s"] * (last[q + "_stderr"] / eps) ** 2, True
    for r in rungs:
        if abs(r[q] - ref) <= eps:
            return r["wall_time_s"], False
    return None, False


def part1(out, figures):
    tables, refs = {}, {}
    for M in (5, 100):
        tables[M] = {m: load(out, f"M{M}_{m}") for m, _ in METHODS}
        b = tables[M]["boltzmann"]["rungs"]
        refs[M] = {q: (b[-1][q], abs(b[-1][q] - b[-2][q])) for q in QUANTITIES}
    print("## Part 1: reference = FE boltzmann finest rung; check against the Monte Carlo")
    for M in (5, 100):
        mc = tables[M]["monte_carlo"]["rungs"][-1]
        for q in QUANTITIES:
            value, unc = refs[M][q]
            z = (value - mc[q]) / mc[q + "_stderr"]
            print(f"M = {M} {q}: boltzmann {value:.10g} (+- {unc:.2g} from the rung before), "
                  f"Monte Carlo {mc[q]:.6g} +- {mc[q + '_stderr']:.2g}, z = {z:.2f}")
    for q in QUANTITIES:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
        for ax, M in zip(axes, (5, 100)):
            ref, unc = refs[M][q]
            for m, label in METHODS:
                rungs = tables[M][m]["rungs"]
                if m == "boltzmann":
                    rungs = rungs[:-1]
                pts = [(r["wall_time_s"], abs(r[q] - ref)) for r in rungs
                       if r.get(q) is not None]
                t, e = zip(*pts)
                line, = ax.loglog(t, [max(x, 1e-16) for x in e], "o-", label=label)
                if m == "monte_carlo":
                    ax.loglog(t, [r[q + "_stderr"] for r in rungs], "--",
                              color=line.get_color(), alpha=0.6,
                              label="Monte Carlo standard error")
            ax.axhline(max(unc, 1e-16), color="gray", ls=":", label="reference uncertainty")
            ax.set_title(f"M = {M}: {q} (reference {ref:.8g})", fontsize=10)
            ax.set_xlabel("wall time [s]")
            ax.set_ylabel(f"|{q} - {q}_exact process|")
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=7)
        fig.tight_layout()
        path = os.path.join(figures, f"accuracy_methods_{q}.png")
        fig.savefig(path, dpi=100)
        print(f"wrote {path}")
    print("\n| M | quantity | method | rung | value | error | wall time [s] |")
    print("|---|---|---|---|---|---|---|")
    for M in (5, 100):
        for q in QUANTITIES:
            ref = refs[M][q][0]
            for m, label in METHODS:
                t = tables[M][m]
                for r in t["rungs"]:
                    err = abs(r[q] - ref)
                    extra = f" +- {r[q + '_stderr']:.2g}" if m == "monte_carlo" else ""
                    print(f"| {M} | {q} | {label} | {t['entry'].split('/')[-1]} = "
                          f"{r['value']:g} | {r[q]:.8g}{extra} | {err:.2g} | "
                          f"{r['wall_time_s']:.3g} |")
    print("\nTime to reach an error eps (first rung at or below eps; Monte Carlo: "
          "first rung with its standard error at or below eps, else extrapolated):")
    print("| M | quantity | eps | " + " | ".join(l for _, l in METHODS) + " |")
    print("|---|---|---|" + "---|" * len(METHODS))
    for M in (5, 100):
        for q in QUANTITIES:
            ref = refs[M][q][0]
            scale = abs(ref) if q != "a2" else 1.0
            for rel in (1e-2, 1e-3, 1e-4, 1e-6):
                eps = rel * scale
                cells = []
                for m, _ in METHODS:
                    rungs = tables[M][m]["rungs"]
                    if m == "boltzmann":
                        rungs = rungs[:-1]
                    t, extrapolated = time_to(rungs, q, ref, eps, m == "monte_carlo")
                    cells.append("never (model error)" if t is None else
                                 f"{t:.3g} s" + (" (extrap.)" if extrapolated else ""))
                print(f"| {M} | {q} | {eps:.2g} | " + " | ".join(cells) + " |")


def part3(out, figures):
    names = [("stat_langevin_density", "langevin, density unknown"),
             ("stat_langevin_ratio", "langevin, Gaussian-ratio unknown"),
             ("stat_kramers_moyal", "kramers-moyal"),
             ("stat_boltzmann_h", "boltzmann, h"),
             ("M5_boltzmann", "boltzmann, p (with D_tr)")]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    print("\n## Part 3: stationary solves at M = 5")
    print("| model | solver | ladder | rung | dofs | wall time [s] | peak MB | T_tr error | "
          "a2 error | reference |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, label in names:
        t = load(out, name)
        rungs = [r for r in t["rungs"] if r["T_tr_error"] is not None]
        for r in t["rungs"]:
            print(f"| {label} | {t['solver']} | {t['entry'].split('/')[-1]} | {r['value']:g} | "
                  f"{r['n_dofs']:.0f} | {r['wall_time_s']:.3g} | {r['peak_memory_mb']:.0f} | "
                  f"{fmt(r['T_tr_error'], 2)} | {fmt(r['a2_error'], 2)} | "
                  f"{t['reference']['T_tr']['kind']} |")
        if not rungs:
            continue
        for ax, x in zip(axes, ("wall_time_s", "n_dofs")):
            line, = ax.loglog([r[x] for r in rungs],
                              [max(r["T_tr_error"], 1e-17) for r in rungs], "o-",
                              label=f"{label}: T_tr")
            ax.loglog([r[x] for r in rungs], [max(r["a2_error"], 1e-17) for r in rungs],
                      "s--", color=line.get_color(), alpha=0.7, label=f"{label}: a2")
    for ax, x in zip(axes, ("wall time [s]", "dofs")):
        ax.set_xlabel(x)
        ax.set_ylabel("discretisation error")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=6)
    axes[0].set_title("M = 5, stationary: error against wall time", fontsize=10)
    axes[1].set_title("error against dofs", fontsize=10)
    fig.tight_layout()
    path = os.path.join(figures, "accuracy_stationary.png")
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


def main():
    out, figures = sys.argv[1], sys.argv[2]
    os.makedirs(figures, exist_ok=True)
    part1(out, figures)
    part3(out, figures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
