"""What the per-run plots (scripts/plot_<task>.py, docs/plots.md) share:
reading granbath's CSV files and summary, the units of the axes (velocities in
thermal speeds sqrt(T_tr/M), times in relaxation times tau = M/Gamma, both of
the Langevin theory in summary.json "theory"), the Gaussian, and saving."""
import csv
import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (the scripts use plot_common.plt)


def summary(path):
    with open(path) as f:
        return json.load(f)


def columns(path):
    """A CSV file as {column: [float or None]} (an empty field: no value)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    table = {name: [] for name in rows[0]}
    for row in rows[1:]:
        for name, x in zip(rows[0], row):
            table[name].append(float(x) if x != "" else None)
    return table


def units(s):
    """(M, thermal speed sqrt(T_tr/M), tau) of the theory of summary \\p s."""
    M = s["physics"]["M"]
    theory = s["theory"]
    return M, math.sqrt(theory["T_tr"] / M), theory["relaxation_time"]


def gaussian(V2, T, M):
    """2D Maxwellian at temperature T (intruder mass M) at |V - <V>|^2 = V2."""
    return M / (2 * math.pi * T) * math.exp(-M * V2 / (2 * T))


def log_axis(ax, values, decades=12):
    """A log y axis over the positive \p values, at most \p decades below
    their peak (round-off and negative undershoots of a density are not the
    picture)."""
    ax.set_yscale("log")
    positive = [v for v in values if v is not None and v > 0]
    if positive:
        peak = max(positive)
        ax.set_ylim(max(min(positive), peak * 10.0 ** -decades) / 2, peak * 2)


def probability_range(T, M, v_s, radii=(), decades=8, margin=1.1):
    """(0, r_max) in thermal speeds for a panel that compares distributions:
    out to where the Gaussian at T (intruder mass M) falls \p decades below
    its peak and to the farthest of \p radii (the Monte Carlo's bins), with
    a margin. Never the mesh's edge: a heavy-tailed FE profile on a
    power-law domain (KM-2 at M = 2 spans ~1300 thermal speeds) would
    squash every curve into the first pixels; its tail is drawn within the
    range, down to the log axis' floor."""
    r_gauss = math.sqrt(2 * T * decades * math.log(10) / M) / v_s
    return 0.0, margin * max([r_gauss] + [r for r in radii if r is not None])


def save_axes(png, axes):
    """The x and y ranges of each panel, in <png stem>.axes.json beside the
    PNG (tests read them: tests/scenes/plots_test.py)."""
    stem = png[:-4] if png.endswith(".png") else png
    with open(stem + ".axes.json", "w") as f:
        json.dump([{"xlim": list(ax.get_xlim()), "ylim": list(ax.get_ylim()),
                    "xlabel": ax.get_xlabel()} for ax in axes], f)


def positive(values):
    """\p values with the non-positive ones as NaN (gaps on a log axis)."""
    return [v if v > 0 else float("nan") for v in values]


def title(fig, s, what):
    fig.suptitle(f"{s.get('scene') or '(in memory)'}: {what}", fontsize=9)


def save(fig, png):
    fig.tight_layout()
    fig.savefig(png, dpi=80)
