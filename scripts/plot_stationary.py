#!/usr/bin/python3
"""stationary.png of a Task = stationary run (docs/plots.md): P along the V_x
axis (V_y = 0, P_slice.csv) against the Langevin Gaussian at the theory's T_tr,
in linear and log scale. granbath runs this after the data files; a failure
here only costs the plot.

Usage: plot_stationary.py SUMMARY.json P_SLICE.csv OUT.png
"""
import sys

import plot_common as pc


def main(summary_path, slice_path, png):
    s = pc.summary(summary_path)
    M, v_s, _ = pc.units(s)
    d = pc.columns(slice_path)
    x = [v / v_s for v in d["V_x"]]
    scale = v_s * v_s  # P in units of M/T_tr
    fig, axes = pc.plt.subplots(1, 2, figsize=(9, 3.6))
    P = [p * scale for p in d["P"]]
    for ax, log in zip(axes, (False, True)):
        ax.plot(x, pc.positive(P) if log else P,
                label="FE, gas model " + s["physics"]["gas_model"])
        ax.plot(x, [g * scale for g in d["P_gaussian"]], "k--", lw=1,
                label=f"Gaussian, Langevin T_tr = {s['theory']['T_tr']:.6g}")
        ax.set_xlabel(r"$V_x / \sqrt{T_{tr}/M}$")
        ax.set_ylabel(r"$P(V_x, 0)\; T_{tr}/M$")
        if log:
            pc.log_axis(ax, P)
        ax.legend(fontsize=7)
    pc.title(fig, s, f"stationary P along V_x, T_tr = {s['T_tr']:.8g}, a2 = {s['a2']:.3g}")
    pc.save(fig, png)


if __name__ == "__main__":
    main(*sys.argv[1:4])
