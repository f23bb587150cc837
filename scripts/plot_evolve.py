#!/usr/bin/python3
"""evolve.png of a Task = evolve run (docs/plots.md), from timeseries.csv and
P_slice.csv: T_tr(t) against the exact Ornstein-Uhlenbeck relaxation
T_tr + (T0 - T_tr) exp(-2t/tau) where the run has an exact transient, a2(t),
the L2 distance to the stationary Langevin Gaussian (log axis), min P and max P,
and P along V_x (V_y = 0) at the start and the end against the Gaussian.
granbath runs this after the data files; a failure here only costs the plot.

Usage: plot_evolve.py SUMMARY.json TIMESERIES.csv P_SLICE.csv OUT.png
"""
import math
import sys

import plot_common as pc


def main(summary_path, series_path, slice_path, png):
    s = pc.summary(summary_path)
    M, v_s, tau = pc.units(s)
    T = s["theory"]["T_tr"]
    ts = pc.columns(series_path)
    t = ts["t_relaxation"]
    fig, axes = pc.plt.subplots(2, 3, figsize=(12, 6.4))
    time_label = r"$t / \tau$,  $\tau = M/\Gamma$"

    ax = axes[0][0]
    ax.plot(t, [x / T for x in ts["T_tr"]], label="FE")
    if any(x is not None for x in ts["L2_exact"]):
        T0 = ts["T_tr"][0]
        ax.plot(t, [(T + (T0 - T) * math.exp(-2 * x)) / T for x in t], "k--", lw=1,
                label=r"exact OU: $T_{tr} + (T_0 - T_{tr}) e^{-2t/\tau}$")
    ax.axhline(1, color="gray", lw=0.5)
    ax.set_ylabel(r"$T_{tr}(t) / T_{tr}^{\rm Langevin}$")
    ax.legend(fontsize=7)

    ax = axes[0][1]
    ax.plot(t, ts["a2"])
    ax.axhline(0, color="gray", lw=0.5)
    ax.set_ylabel(r"$a_2(t)$")

    ax = axes[0][2]
    l2 = [(x, y) for x, y in zip(t, ts["L2_stationary"]) if y is not None and y > 0]
    if l2:
        ax.semilogy(*zip(*l2))
    ax.set_ylabel(r"$\|P - G_{\rm Langevin}\|_2$ (scaled)")

    ax = axes[1][0]
    ax.plot(t, ts["min_P"], label="min P")
    ax.plot(t, ts["max_P"], label="max P")
    ax.axhline(0, color="gray", lw=0.5)
    ax.set_ylabel(r"$P\; T_{tr}/M$ (scaled)")
    ax.legend(fontsize=7)
    for a in (axes[0][0], axes[0][1], axes[0][2], axes[1][0]):
        a.set_xlabel(time_label)

    d = pc.columns(slice_path)
    x = [v / v_s for v in d["V_x"]]
    dim = s["physics"].get("d", 2)
    scale = v_s ** dim  # P in units of (M/T_tr)^(d/2)
    unit = r"(T_{tr}/M)^{3/2}" if dim == 3 else r"T_{tr}/M"
    at = "0, 0" if dim == 3 else "0"
    # No P_initial after a run on stage meshes (the last mesh need not hold
    # the start).
    P0 = [p * scale for p in d.get("P_initial", [])]
    P = [p * scale for p in d["P"]]
    # Where the Gaussians at the start's, the end's and the theory's T_tr
    # carry probability down to the log axis' floor (12 decades), about the
    # start's and the end's means: not the mesh (KM-2's power-law domain at
    # M = 2 spans hundreds of thermal speeds).
    T_max = max([T, ts["T_tr"][0], ts["T_tr"][-1]])
    reach = pc.probability_range(T_max, M, v_s, decades=12)[1]
    centres = [ts["mean_vx"][0] / v_s, ts["mean_vx"][-1] / v_s]
    for ax, log in zip((axes[1][1], axes[1][2]), (False, True)):
        ax.set_xlim(min(centres) - reach, max(centres) + reach)
        if P0:
            ax.plot(x, pc.positive(P0) if log else P0, label="t = 0")
        ax.plot(x, pc.positive(P) if log else P, label=f"t = {t[-1]:.3g} tau")
        ax.plot(x, [g * scale for g in d["P_gaussian"]], "k--", lw=1,
                label="stationary Langevin Gaussian")
        ax.set_xlabel(r"$V_x / \sqrt{T_{tr}/M}$")
        ax.set_ylabel(rf"$P(V_x, {at})\; {unit}$")
        if log:
            pc.log_axis(ax, P + P0)
        ax.legend(fontsize=7)
    pc.title(fig, s, f"evolve (d = {dim}), gas model {s['physics']['gas_model']}, "
                     f"M = {M:g}")
    pc.save(fig, png)
    pc.save_axes(png, [a for row in axes for a in row])


if __name__ == "__main__":
    main(*sys.argv[1:5])
