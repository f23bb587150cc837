#!/usr/bin/python3
"""monte_carlo.png of a Task = monte-carlo run (docs/plots.md): every bin of
histogram.csv against |V - <V>|, with its standard error, beside the Gaussian at
the measured T_tr (linear and log scale: the log shows the tails), and the
velocity autocorrelation C(t)/C(0) of autocorrelation.csv with its 1-sigma band
against exp(-t/tau). granbath runs this after the data files; a failure here
only costs the plot.

Usage: plot_monte_carlo.py SUMMARY.json HISTOGRAM.csv AUTOCORRELATION.csv OUT.png
"""
import math
import sys

import plot_common as pc


def histogram_panels(axes, s, histogram_path, T, mean, label):
    """The histogram's bins against |V - <V>| and the Gaussian at T, one
    panel per (axis, log scale) in \p axes."""
    M, v_s, _ = pc.units(s)
    h = pc.columns(histogram_path)
    r, p, e = [], [], []
    for vx, vy, density, err in zip(h["vx"], h["vy"], h["density"], h["stderr"]):
        if density > 0:
            r.append(math.hypot(vx - mean[0], vy - mean[1]) / v_s)
            p.append(density * v_s * v_s)
            e.append(err * v_s * v_s)
    xlim = pc.probability_range(T, M, v_s, r)
    rr = [i * xlim[1] / 200 for i in range(201)]
    for ax, log in axes:
        ax.errorbar(r, p, yerr=e, fmt=".", ms=2, lw=0.5, alpha=0.6,
                    label="Monte Carlo, histogram bins")
        ax.plot(rr, [pc.gaussian((x * v_s) ** 2, T, M) * v_s * v_s for x in rr], "k--",
                lw=1, label=label)
        ax.set_xlabel(r"$|V - \langle V\rangle| / \sqrt{T_{tr}/M}$")
        # In 3D the histogram is the (V_x, V_y) marginal, whose Gaussian is
        # the 2D one at the same T_tr.
        if s.get("dimension", 2) == 3:
            ax.set_xlabel(r"$|(V_x, V_y) - \langle\cdot\rangle| / \sqrt{T_{tr}/M}$")
            ax.set_ylabel(r"$P(V_x, V_y)\; T_{tr}/M$ (marginal of d = 3)")
        else:
            ax.set_ylabel(r"$P(V)\; T_{tr}/M$")
        if log:
            pc.log_axis(ax, p, decades=8)
        ax.set_xlim(*xlim)
        ax.legend(fontsize=7)
    return xlim


def autocorrelation_panel(ax, s, path):
    _, _, tau = pc.units(s)
    c = pc.columns(path)
    t = [x / tau for x in c["t"]]
    C0 = c["C"][0]
    C = [x / C0 for x in c["C"]]
    err = [x / C0 for x in c["stderr"]]
    ax.plot(t, C, label="Monte Carlo")
    ax.fill_between(t, [a - b for a, b in zip(C, err)], [a + b for a, b in zip(C, err)],
                    alpha=0.3, label="1 standard error")
    ax.plot(t, [math.exp(-x) for x in t], "k--", lw=1, label=r"$e^{-t/\tau}$ (Langevin)")
    ax.set_yscale("log")
    ax.set_ylim(max(1e-4, min([x for x in C if x > 0], default=1e-4)) / 2, 1.5)
    ax.set_xlabel(r"$t / \tau$,  $\tau = M/\Gamma$")
    ax.set_ylabel(r"$C(t) / C(0)$")
    ax.legend(fontsize=7)


def main(summary_path, histogram_path, autocorrelation_path, png):
    s = pc.summary(summary_path)
    fig, axes = pc.plt.subplots(1, 3, figsize=(13, 3.8))
    T = s["T_tr"]
    histogram_panels([(axes[0], False), (axes[1], True)], s, histogram_path, T, s.get("mean_velocity", [0, 0]),
                     f"Gaussian at the measured T_tr = {T:.5g}")
    autocorrelation_panel(axes[2], s, autocorrelation_path)
    pc.title(fig, s, f"master-equation Monte Carlo, M = {s['physics']['M']:g}, "
                     f"T_tr = {T:.5g} +- {s.get('T_tr_stderr', float('nan')):.2g} "
                     f"(Langevin {s['theory']['T_tr']:.5g})")
    pc.save(fig, png)


if __name__ == "__main__":
    main(*sys.argv[1:5])
