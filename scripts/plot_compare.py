#!/usr/bin/python3
"""compare.png of a Task = compare run (docs/plots.md): the Monte Carlo's
velocity autocorrelation (1-sigma band) with each FE model's
(fe_autocorrelation_<model>.csv), both divided by the Monte Carlo's C(0),
against the Langevin exp(-t/tau), and P along V_x: each FE model's profile (fe_profile_<model>.csv) beside the Monte Carlo
histogram (bins against |V - <V>|) and the Gaussian at the Monte Carlo's T_tr, on
a log scale. The figures of docs/comparison.md are scripts/plot_comparison.py.
granbath runs this after the data files; a failure here only costs the plot.

Usage: plot_compare.py SUMMARY.json HISTOGRAM.csv AUTOCORRELATION.csv OUT.png
"""
import os
import sys

import plot_common as pc
import plot_monte_carlo as mcplot


def main(summary_path, histogram_path, autocorrelation_path, png):
    s = pc.summary(summary_path)
    mc = dict(s["monte_carlo"], physics=s["physics"], theory=s["theory"])
    M, v_s, tau = pc.units(s)
    directory = os.path.dirname(os.path.abspath(png))
    models = s["comparison"]["models"]
    fig, axes = pc.plt.subplots(1, 2, figsize=(10, 3.8))
    mcplot.autocorrelation_panel(axes[0], mc, autocorrelation_path)
    # The right panel's range is the Monte Carlo's and its Gaussian's
    # (plot_common.probability_range), whatever the FE meshes span.
    xlim = mcplot.histogram_panels([(axes[1], True)], mc, histogram_path, mc["T_tr"],
                                   mc.get("mean_velocity", [0, 0]),
                                   f"Gaussian at the Monte Carlo T_tr = {mc['T_tr']:.5g}")
    C0 = pc.columns(autocorrelation_path)["C"][0]  # the Monte Carlo's C(0)
    for model in models:
        corr = os.path.join(directory, f"fe_autocorrelation_{model}.csv")
        if os.path.exists(corr):
            c = pc.columns(corr)
            axes[0].plot([x / tau for x in c["t"]], [x / C0 for x in c["C"]], lw=1,
                         label=f"FE {model}")
        profile = os.path.join(directory, f"fe_profile_{model}.csv")
        if os.path.exists(profile):
            p = pc.columns(profile)
            points = [(abs(x) / v_s, y * v_s * v_s) for x, y in zip(p["vx"], p["P"]) if y > 0]
            if points:
                # In 3D the profile is the (V_x, V_y) marginal, as the histogram.
                along = "marginal along V_x" if s.get("physics", {}).get("d", 2) == 3 \
                    else "along V_x"
                axes[1].plot(*zip(*sorted(points)), lw=1, label=f"FE {model}, {along}")
    axes[1].set_xlim(*xlim)
    for ax in axes:
        ax.legend(fontsize=7)
    pc.title(fig, s, f"compare, M = {M:g}")
    pc.save(fig, png)
    pc.save_axes(png, axes)


if __name__ == "__main__":
    main(*sys.argv[1:5])
