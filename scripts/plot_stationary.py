#!/usr/bin/python3
"""stationary.png of a Task = stationary run (docs/plots.md): P(V) as a map
(P_map.csv, log colour scale), its radial profile about the run's mean
velocity (P_radial.csv: the angular mean with its min-max band) against the
Gaussians at the run's and the theory's T_tr on a log scale, the relative
deviation of the angular mean from the theory's Gaussian, and P along the V_x
axis (P_slice.csv). granbath runs this after the data files; a failure here
only costs the plot.

Usage: plot_stationary.py SUMMARY.json P_SLICE.csv P_MAP.csv P_RADIAL.csv OUT.png
"""
import sys

import plot_common as pc


def density_label(s):
    """P's unit in the labels: (T_tr/M)^(d/2), with d the run's dimension."""
    return r"(T_{tr}/M)^{3/2}" if dimension(s) == 3 else r"T_{tr}/M"


def dimension(s):
    return s["physics"].get("d", 2)


def draw_slice(ax, s, d, v_s, scale):
    x = [v / v_s for v in d["V_x"]]
    P = [p * scale for p in d["P"]]
    ax.plot(x, pc.positive(P), label="FE, gas model " + s["physics"]["gas_model"])
    ax.plot(x, [g * scale for g in d["P_gaussian"]], "k--", lw=1,
            label=f"Gaussian, Langevin T_tr = {s['theory']['T_tr']:.6g}")
    ax.set_xlabel(r"$V_x / \sqrt{T_{tr}/M}$")
    at = "0, 0" if dimension(s) == 3 else "0"
    ax.set_ylabel(rf"$P(V_x, {at})\; {density_label(s)}$")
    pc.log_axis(ax, P)
    # Where the Gaussians at the theory's and the run's T_tr carry
    # probability down to the log axis' floor (12 decades), about the run's
    # mean, not the mesh (KM-2's power-law domain at M = 2 spans ~1300).
    M = s["physics"]["M"]
    reach = pc.probability_range(max(s["theory"]["T_tr"], s["T_tr"]), M, v_s, decades=12)[1]
    centre = s.get("mean_velocity", [0, 0])[0] / v_s
    ax.set_xlim(centre - reach, centre + reach)
    ax.set_title("along the V_x axis", fontsize=8)
    ax.legend(fontsize=7)


def draw_map(fig, ax, s, m, v_s, scale):
    from matplotlib.colors import LogNorm
    xs = sorted(set(m["V_x"]))
    ys = sorted(set(m["V_y"]))
    nx = len(xs)
    grid = [[float("nan")] * nx for _ in ys]
    for k, p in enumerate(m["P"]):
        value = p * scale if p is not None else float("nan")
        grid[k // nx][k % nx] = value if value > 0 else float("nan")
    peak = max(v for row in grid for v in row if v == v)
    image = ax.pcolormesh([x / v_s for x in xs], [y / v_s for y in ys], grid,
                          norm=LogNorm(vmin=peak * 1e-8, vmax=peak), shading="nearest")
    ax.set_aspect("equal")
    ax.set_xlabel(r"$V_x / \sqrt{T_{tr}/M}$")
    ax.set_ylabel(r"$V_y / \sqrt{T_{tr}/M}$")
    unit = "(T_tr/M)^(3/2)" if dimension(s) == 3 else "T_tr/M"
    plane = ", plane V_z = <V_z>" if dimension(s) == 3 else ""
    ax.set_title(f"P(V) {unit} (log colour; white: P <= 0){plane}", fontsize=8)
    fig.colorbar(image, ax=ax, shrink=0.85)


def draw_radial(ax_log, ax_dev, s, r, v_s, scale):
    x = [v / v_s for v in r["radius"]]
    mean = [p * scale for p in r["P_mean"]]
    lo = [p * scale for p in r["P_min"]]
    hi = [p * scale for p in r["P_max"]]
    theory = [g * scale for g in r["P_gaussian_theory"]]
    run = [g * scale for g in r["P_gaussian_run"]]
    ax_log.fill_between(x, pc.positive(lo), pc.positive(hi), color="C0", alpha=0.3,
                        label="min-max over the angle")
    ax_log.plot(x, pc.positive(mean), color="C0", label="FE, angular mean")
    ax_log.plot(x, theory, "k--", lw=1,
                label=f"Gaussian, Langevin T_tr = {s['theory']['T_tr']:.6g}")
    ax_log.plot(x, run, "r:", lw=1, label=f"Gaussian, run's T_tr = {s['T_tr']:.6g}")
    pc.log_axis(ax_log, mean)
    ax_log.set_xlabel(r"$|V - \langle V\rangle| / \sqrt{T_{tr}/M}$")
    ax_log.set_ylabel(rf"$P\; {density_label(s)}$")
    over = "sphere" if dimension(s) == 3 else "circle"
    ax_log.set_title(f"radial profile about <V> (mean over the {over})", fontsize=8)
    ax_log.legend(fontsize=7)
    # Relative deviation from the theory's Gaussian over the core, where
    # that Gaussian is above 1e-4 of its peak (the tails are the log panel's).
    keep = [i for i, g in enumerate(theory) if g > 1e-4 * theory[0]]
    xd = [x[i] for i in keep]
    ax_dev.fill_between(xd, [lo[i] / theory[i] - 1 for i in keep],
                        [hi[i] / theory[i] - 1 for i in keep], color="C0", alpha=0.3,
                        label="min-max over the angle")
    ax_dev.plot(xd, [mean[i] / theory[i] - 1 for i in keep], "C0-", label="angular mean")
    ax_dev.plot(xd, [run[i] / theory[i] - 1 for i in keep], "r:", lw=1,
                label="Gaussian at the run's T_tr")
    ax_dev.axhline(0, color="k", lw=0.5)
    ax_dev.set_xlabel(r"$|V - \langle V\rangle| / \sqrt{T_{tr}/M}$")
    ax_dev.set_ylabel("P / Gaussian(Langevin T_tr) - 1")
    ax_dev.set_title("relative deviation from the Langevin Gaussian (core)", fontsize=8)
    ax_dev.legend(fontsize=7)


def main(argv):
    summary_path, slice_path, map_path, radial_path, png = argv[:5]
    s = pc.summary(summary_path)
    M, v_s, _ = pc.units(s)
    scale = v_s ** dimension(s)  # P in units of (M/T_tr)^(d/2)
    d = pc.columns(slice_path)
    fig, axes = pc.plt.subplots(2, 2, figsize=(10, 8))
    draw_map(fig, axes[0][0], s, pc.columns(map_path), v_s, scale)
    draw_radial(axes[0][1], axes[1][0], s, pc.columns(radial_path), v_s, scale)
    draw_slice(axes[1][1], s, d, v_s, scale)
    mean = ", ".join(f"{u:.3g}" for u in s.get("mean_velocity", [0, 0]))
    pc.title(fig, s, f"stationary P (d = {dimension(s)}), T_tr = {s['T_tr']:.8g}, "
                     f"a2 = {s['a2']:.3g}, <V> = ({mean})")
    pc.save(fig, png)
    pc.save_axes(png, [axes[0][0], axes[0][1], axes[1][0], axes[1][1]])


if __name__ == "__main__":
    main(sys.argv[1:])
