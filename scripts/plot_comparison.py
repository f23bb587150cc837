#!/usr/bin/python3
"""Figures of docs/comparison.md from the Task = compare runs of the paper scenes.

Reads OUTPUT_ROOT/fig1_M<M>_compare/ for M = 100, 25, 5, 2 (what
`granbath parameters/paper/fig1_M<M>_compare.prm` writes, run from the repository
root), and writes into FIGURES:

  comparison_autocorrelation.png        C(t) = <V_x(t) V_x(0)>: Monte Carlo with its
                                        1-sigma band, FE langevin and
                                        kramers-moyal, Langevin theory line
                                        (T_tr/M) exp(-Gamma t/M)
  comparison_velocity_distribution.png  radial P(|V|) on a log scale: Monte Carlo
                                        (shell averages of the 2D histogram), FE
                                        profiles along +V_x, and the Gaussian at
                                        the Monte Carlo's T_tr

Usage: scripts/plot_comparison.py [OUTPUT_ROOT [FIGURES]]
       (defaults: output/paper, docs/figures)
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MASSES = [100, 25, 5, 2]
MODEL_STYLE = {
    "langevin": dict(color="tab:blue", marker="o", linestyle="none", markersize=3.5,
                     markerfacecolor="none"),
    "kramers-moyal": dict(color="tab:red", linestyle="-", linewidth=1.5),
}


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def load(root, M):
    d = os.path.join(root, f"fig1_M{M}_compare")
    with open(os.path.join(d, "summary.json")) as f:
        summary = json.load(f)
    models = summary["comparison"]["models"]
    return dict(
        dir=d,
        summary=summary,
        models=models,
        mc_C=read_csv(os.path.join(d, "autocorrelation.csv")),
        fe_C={m: read_csv(os.path.join(d, f"fe_autocorrelation_{m}.csv")) for m in models},
        histogram=read_csv(os.path.join(d, "histogram.csv")),
        profile={m: read_csv(os.path.join(d, f"fe_profile_{m}.csv")) for m in models},
    )


def plot_autocorrelation(runs, path):
    fig, axes = plt.subplots(2, 2, figsize=(10, 8), sharex=True)
    for ax, (M, run) in zip(axes.flat, runs.items()):
        th = run["summary"]["theory"]
        tau, C0 = th["relaxation_time"], th["T_tr"] / M
        mc = run["mc_C"]
        t = [x / tau for x in mc["t"]]
        c = [x / C0 for x in mc["C"]]
        e = [x / C0 for x in mc["stderr"]]
        # Only where the Monte Carlo resolves C (log axis).
        keep = [i for i in range(len(t)) if c[i] > 2 * e[i]]
        ax.fill_between([t[i] for i in keep], [c[i] - e[i] for i in keep],
                        [c[i] + e[i] for i in keep], color="0.6", alpha=0.5, linewidth=0,
                        label="Monte Carlo ±1σ")
        ax.plot([t[i] for i in keep], [c[i] for i in keep], color="k", linewidth=1,
                label="Monte Carlo (exact)")
        tt = [8 * i / 200 for i in range(201)]
        ax.plot(tt, [math.exp(-x) for x in tt], color="tab:green", linestyle=":",
                linewidth=2, label=r"theory $(T_{tr}/M)\,e^{-\Gamma t/M}$")
        for m in run["models"]:
            fe = run["fe_C"][m]
            ax.plot([x / tau for x in fe["t"]], [x / C0 for x in fe["C"]],
                    label=f"FE {m}", **MODEL_STYLE.get(m, {}))
        rate = run["summary"]["comparison"]["decay_rate"]
        km = rate.get("kramers-moyal", {}).get("value", float("nan"))
        ax.set_title(f"M = {M}: −C′(0)/C(0) in Γ/M: MC {rate['monte_carlo']['value'] * tau:.4f}, "
                     f"KM-2 {km * tau:.4f}, Langevin 1", fontsize=10)
        ax.set_yscale("log")
        ax.set_ylim(3e-4, 1.5)
        ax.set_xlim(0, 8)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(r"$t\,\Gamma/M$")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"$C(t)\,/\,(T_{tr}^{L}/M)$")
    axes[0, 0].legend(fontsize=8, loc="lower left")
    fig.suptitle("Velocity autocorrelation, paper Fig. 1 setting (α = 0.8, φ = 0.00785, bath on)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def radial_histogram(run, v_ref):
    """Shell averages of the 2D histogram density, in units of v_ref."""
    h = run["histogram"]
    xs = sorted(set(h["vx"]))
    width = xs[1] - xs[0]
    n_shells = int(max(xs) / width) + 1
    sums = [0.0] * n_shells
    var = [0.0] * n_shells
    count = [0] * n_shells
    for vx, vy, p, s in zip(h["vx"], h["vy"], h["density"], h["stderr"]):
        k = int(math.hypot(vx, vy) / width)
        if k < n_shells:
            sums[k] += p
            var[k] += s * s
            count[k] += 1
    r, P, E = [], [], []
    for k in range(n_shells):
        if count[k] and sums[k] > 0:
            r.append((k + 0.5) * width / v_ref)
            P.append(sums[k] / count[k] * v_ref**2)
            E.append(math.sqrt(var[k]) / count[k] * v_ref**2)
    return r, P, E


def plot_distribution(runs, path):
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5), sharex=True,
                             gridspec_kw=dict(height_ratios=[2, 1]))
    for col, (M, run) in enumerate(runs.items()):
        ax, rax = axes[0, col], axes[1, col]
        th = run["summary"]["theory"]
        v_ref = math.sqrt(th["T_tr"] / M)
        T_mc = run["summary"]["comparison"]["T_tr"]["monte_carlo"]["value"]
        ratio_T = th["T_tr"] / T_mc

        def gauss(x):  # Gaussian at the Monte Carlo T_tr, in units of v_ref
            return ratio_T / (2 * math.pi) * math.exp(-0.5 * ratio_T * x * x)

        r, P, E = radial_histogram(run, v_ref)
        keep = [i for i in range(len(r)) if P[i] > 2 * E[i]]
        for a, f in [(ax, lambda i: 1.0), (rax, lambda i: 1.0 / gauss(r[i]))]:
            a.errorbar([r[i] for i in keep], [P[i] * f(i) for i in keep],
                       yerr=[E[i] * f(i) for i in keep], color="k", marker=".",
                       linestyle="none", markersize=4, zorder=3,
                       label="Monte Carlo (exact), shells")
        for m in run["models"]:
            pr = run["profile"][m]
            pts = [(x / v_ref, p * v_ref**2) for x, p in zip(pr["vx"], pr["P"])
                   if x / v_ref <= 7.5 and p > 0]
            style = dict(MODEL_STYLE.get(m, {}))
            if m == "langevin":
                pts = pts[::6]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], label=f"FE {m}", **style)
            rax.plot([p[0] for p in pts], [p[1] / gauss(p[0]) for p in pts], **style)
        q = [7.5 * i / 300 for i in range(301)]
        ax.plot(q, [gauss(x) for x in q], color="tab:green", linestyle="--", linewidth=1.2,
                zorder=4, label=r"Gaussian at the MC $T_{tr}$")
        rax.axhline(1.0, color="tab:green", linestyle="--", linewidth=1.2)
        a2 = run["summary"]["comparison"]["a2"]
        km = a2.get("kramers-moyal", {}).get("value", float("nan"))
        ax.set_title(f"M = {M}: a2 MC {a2['monte_carlo']['value']:.4f} ± "
                     f"{a2['monte_carlo']['stderr']:.4f}, KM-2 {km:.3f}", fontsize=10)
        ax.set_yscale("log")
        ax.set_ylim(1e-9, 0.5)
        rax.set_yscale("log")
        rax.set_ylim(0.3, 30)
        rax.set_xlim(0, 7.5)
        for a in (ax, rax):
            a.grid(True, which="both", alpha=0.3)
        rax.set_xlabel(r"$|V|\,/\sqrt{T_{tr}^{L}/M}$")
    axes[0, 0].set_ylabel(r"$P(V)\;T_{tr}^{L}/M$")
    axes[1, 0].set_ylabel("P / Gaussian at MC $T_{tr}$")
    axes[0, 0].legend(fontsize=8, loc="lower left")
    fig.suptitle("Stationary P(V) along |V| (MC: shell averages; FE: along +V_x), "
                 "paper Fig. 1 setting (α = 0.8, φ = 0.00785, bath on)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "output/paper"
    figures = sys.argv[2] if len(sys.argv) > 2 else "docs/figures"
    os.makedirs(figures, exist_ok=True)
    runs = {M: load(root, M) for M in MASSES}
    for name, plot in [("comparison_autocorrelation.png", plot_autocorrelation),
                       ("comparison_velocity_distribution.png", plot_distribution)]:
        path = os.path.join(figures, name)
        plot(runs, path)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
