#!/usr/bin/python3
"""The plot of every run (docs/plots.md) and the data it shows.

Usage: plots_test.py GRANBATH CASE SCENE [PNG]

  png SCENE PNG     the run exits 0 with summary.json "plot" = PNG, a PNG file of
                    nonzero size, and no warning about it.
  stationary SCENE  (a Langevin stationary run) P_slice.csv: its Gaussian column
                    is the Langevin Gaussian at the theory's T_tr (1e-13), its
                    trapezoid integral in V_x is the exact slice integral
                    sqrt(M/(2 pi T_tr)) and P(0, 0) is M/(2 pi T_tr), both
                    within the run's relative error estimate of P (P_L1_error),
                    never below 1e-12 (round-off of the sum).
  evolve SCENE      (bath alone from a Gaussian at the scene's Initial
                    condition/Temperature T0) P_slice.csv: P_initial is the
                    Gaussian at T0 and P the exact Gaussian at T(t_end) = T_b +
                    (T0 - T_b) exp(-2 t_end/tau), within the run's error
                    estimate (P_L1_error, relative to the peak); timeseries.csv's
                    T_tr(t), drawn against that curve, within T_tr_error of it at
                    t_end.
  monte-carlo SCENE (bath alone: Maxwellian at T_b, C(t) = C(0) exp(-t/tau))
                    histogram.csv and its outside fraction sum to 1; the bins
                    against the exact bin averages of the Gaussian at the
                    measured T_tr: chi^2 per bin below 1.5; autocorrelation.csv:
                    C(t)/C(0) within 4 standard errors of exp(-t/tau) at every
                    lag up to 3 tau.
  radial SCENE      (a Langevin stationary run, any gas drift u) P_radial.csv,
                    the profile about the run's <V>: its Gaussian columns are
                    the 2D Gaussians at the run's and the theory's T_tr (1e-13),
                    the angular mean is the theory's Gaussian within the run's
                    error estimate (P_L1_error of the peak, never below 1e-12)
                    and the angular spread max - min is round-off (1e-12 of the
                    peak: the state is isotropic about <V>); P_map.csv is the
                    Gaussian about the theory's mean on every grid point
                    within the same estimate, on a grid of 5 thermal speeds
                    around <V>.
  isotropic SCENE   (a stationary run with rotation-invariant coefficients)
                    the angular spread of P_radial.csv is discretisation error:
                    with one element degree more (a second run) it falls by
                    more than 4; on both, 2 pi int r P_mean dr (Simpson) is 1
                    within the run's P_L1_error plus the same rule's error on
                    the Gaussian at the run's T_tr and its tail. (Both
                    cases) stationary.png's V_x panel spans where the
                    Gaussians at the theory's and the run's T_tr are above
                    its floor, at most twice that (stationary.axes.json).
  anisotropic SCENE (a stationary run not isotropic about its mean) the angular
                    spread is the operator's: with one element degree more it
                    changes by less than a tenth of itself; the mass as for
                    isotropic.
  compare-range SCENE PNG
                    (Task = compare with a kramers-moyal row on KM-2's
                    power-law domain) the PNG as for png, and the right
                    panel's x range (compare.axes.json beside it) is where the
                    compared distributions carry probability: it holds every
                    Monte Carlo bin, the Gaussian at the Monte Carlo T_tr has
                    fallen below the panel's floor by its end, and it is at
                    most twice the larger of those two radii, while the
                    kramers-moyal profile spans more than 10 times it (so a
                    range from the widest mesh would fail).
  slice-range SCENE PNG
                    (a stationary run on KM-2's power-law domain) the PNG as
                    for png, the V_x panel's range as for isotropic, and the
                    mesh spans more than 10 times it.
  evolve-range SCENE PNG
                    (an evolve on KM-2's power-law domain) the PNG as for
                    png, evolve.png's two V_x panels (evolve.axes.json) span
                    where the Gaussians at the start's, the end's and the
                    theory's T_tr carry probability (12 decades) about the
                    start's and the end's mean, at most twice that, and the
                    mesh spans more than 10 times it.
  off SCENE         (Output/Plot = false) exit 0, no PNG, P_slice.csv written,
                    "plot" = "skipped: Output/Plot = false", no warning.
  nomatplotlib SCENE PNG
                    GRANBATH_PYTHON = an interpreter without matplotlib
                    (/usr/bin/python3 -S): exit 0, no PNG, "plot" =
                    "skipped: ..." naming matplotlib, one warning line on stderr
                    and in summary.json.
"""
import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def run(granbath, scene, out, env=None):
    return subprocess.run([granbath, scene, "--output", out], capture_output=True,
                          text=True, env=env)


def columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: [float(r[i]) if r[i] != "" else None for r in rows[1:]]
            for i, name in enumerate(rows[0])}


def summary(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def pngs(out):
    return sorted(f for f in os.listdir(out) if f.endswith(".png"))


def trapezoid(x, y):
    return sum((x[i + 1] - x[i]) * (y[i + 1] + y[i]) / 2 for i in range(len(x) - 1))


def parameter(out, subsection, name):
    """A value of parameters.prm (ShortPRM) in \\p subsection."""
    text = open(os.path.join(out, "parameters.prm")).read()
    block = re.search(r"subsection " + subsection + r"\n(.*?)\n\s*end", text, re.S)
    return float(re.search(r"set " + name + r"\s*=\s*(\S+)", block.group(1)).group(1))


def check_png(out, s, png, stderr):
    failures = []
    if s.get("plot") != png:
        failures.append(f"summary.json plot = {s.get('plot')!r}, expected {png!r}")
    path = os.path.join(out, png)
    if not os.path.isfile(path) or os.path.getsize(path) == 0:
        failures.append(f"{png} missing or empty")
    else:
        with open(path, "rb") as f:
            if f.read(8) != PNG_SIGNATURE:
                failures.append(f"{png} is not a PNG")
    if "no " + png in stderr:
        failures.append("a warning about the plot: " + stderr)
    if os.path.exists(os.path.join(out, ".summary-for-plot.json")):
        failures.append("the summary copy for the plot was left behind")
    return failures


def check_compare_range(out, s):
    failures = []
    with open(os.path.join(out, "compare.axes.json")) as f:
        panel = json.load(f)[1]
    x_lo, x_hi = panel["xlim"]
    floor = panel["ylim"][0]
    mc = s["monte_carlo"]
    M = s["physics"]["M"]
    v_s = math.sqrt(s["theory"]["T_tr"] / M)
    mean = mc.get("mean_velocity", [0, 0])
    h = columns(os.path.join(out, "histogram.csv"))
    bins = [math.hypot(x - mean[0], y - mean[1]) / v_s
            for x, y, d in zip(h["vx"], h["vy"], h["density"]) if d > 0]
    # The Gaussian at the Monte Carlo's T_tr, in the panel's units, and the
    # radius where it falls below the panel's floor (bisection).
    T = mc["T_tr"]
    gauss = lambda r: M / (2 * math.pi * T) * math.exp(-M * (r * v_s) ** 2 / (2 * T)) * v_s ** 2
    lo, hi = 0.0, 1e3
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if gauss(mid) > floor else (lo, mid)
    r_floor = hi
    km = columns(os.path.join(out, "fe_profile_kramers-moyal.csv"))
    km_span = max(abs(x) for x in km["vx"]) / v_s
    print(f"right panel x in [{x_lo:.3g}, {x_hi:.3g}], farthest bin {max(bins):.3g}, "
          f"Gaussian below the floor {floor:.3g} from {r_floor:.3g}, kramers-moyal mesh "
          f"to {km_span:.4g} thermal speeds")
    if x_lo > 0 or x_hi < max(bins):
        failures.append(f"x range [{x_lo:.3g}, {x_hi:.3g}] misses Monte Carlo bins "
                        f"(farthest at {max(bins):.3g})")
    if x_hi < r_floor:
        failures.append(f"x range ends at {x_hi:.3g}, where the Gaussian is still above "
                        f"the floor (until {r_floor:.3g})")
    if x_hi > 2 * max(max(bins), r_floor):
        failures.append(f"x range ends at {x_hi:.3g}, more than twice where the "
                        f"distributions carry probability ({max(max(bins), r_floor):.3g})")
    if km_span < 10 * x_hi:
        failures.append(f"the kramers-moyal profile spans only {km_span:.3g}: the scene "
                        f"does not test the range")
    return failures


def check_slice_range(out, s):
    """stationary.png's panel along V_x (stationary.axes.json, the 4th)
    spans where the Gaussians at the theory's and the run's T_tr are above
    the log axis' floor (12 decades below their peak), at most twice that,
    never the mesh (KM-2's power-law domain spans hundreds of thermal
    speeds)."""
    with open(os.path.join(out, "stationary.axes.json")) as f:
        lo, hi = json.load(f)[3]["xlim"]
    M = s["physics"]["M"]
    v_s = math.sqrt(s["theory"]["T_tr"] / M)
    T = max(s["theory"]["T_tr"], s["T_tr"])
    reach = math.sqrt(2 * T * 12 * math.log(10) / M) / v_s  # G(r) = 1e-12 G(0)
    centre = s["mean_velocity"][0] / v_s
    mesh = max(abs(x) for x in columns(os.path.join(out, "P_slice.csv"))["V_x"]) / v_s
    print(f"slice panel x in [{lo:.3g}, {hi:.3g}], Gaussians above the floor within "
          f"{reach:.3g} of {centre:.3g}, mesh to {mesh:.4g}")
    failures = []
    if lo > centre - reach or hi < centre + reach:
        failures.append(f"slice x range [{lo:.3g}, {hi:.3g}] cuts the Gaussians "
                        f"(+-{reach:.3g} about {centre:.3g})")
    if hi - lo > 4 * reach:
        failures.append(f"slice x range [{lo:.3g}, {hi:.3g}] is wider than twice where the "
                        f"Gaussians carry probability (+-{reach:.3g})")
    return failures


def check_evolve_range(out, s):
    """evolve.png's V_x panels (evolve.axes.json, the 5th and 6th) span
    where the Gaussians at the start's, the end's and the theory's T_tr are
    above the log axis' floor (12 decades below their peak) about the
    start's and the end's mean, at most twice that, never the mesh."""
    with open(os.path.join(out, "evolve.axes.json")) as f:
        panels = json.load(f)[4:6]
    M = s["physics"]["M"]
    v_s = math.sqrt(s["theory"]["T_tr"] / M)
    ts = columns(os.path.join(out, "timeseries.csv"))
    T = max(s["theory"]["T_tr"], ts["T_tr"][0], ts["T_tr"][-1])
    reach = math.sqrt(2 * T * 12 * math.log(10) / M) / v_s  # G(r) = 1e-12 G(0)
    lo_need = min(ts["mean_vx"][0], ts["mean_vx"][-1]) / v_s - reach
    hi_need = max(ts["mean_vx"][0], ts["mean_vx"][-1]) / v_s + reach
    mesh = max(abs(x) for x in columns(os.path.join(out, "P_slice.csv"))["V_x"]) / v_s
    failures = []
    for k, p in enumerate(panels):
        lo, hi = p["xlim"]
        print(f"V_x panel {k + 1}: x in [{lo:.3g}, {hi:.3g}], Gaussians above the floor "
              f"within [{lo_need:.3g}, {hi_need:.3g}], mesh to {mesh:.4g}")
        if lo > lo_need or hi < hi_need:
            failures.append(f"V_x panel {k + 1}: [{lo:.3g}, {hi:.3g}] cuts the Gaussians "
                            f"([{lo_need:.3g}, {hi_need:.3g}])")
        if hi - lo > 2 * (hi_need - lo_need):
            failures.append(f"V_x panel {k + 1}: [{lo:.3g}, {hi:.3g}] is wider than twice "
                            f"where the Gaussians carry probability")
        if mesh < 10 * (hi - lo) / 2:
            failures.append(f"the mesh spans only {mesh:.3g}: the scene does not test the range")
    return failures


def check_stationary(out, s):
    failures = []
    M, T = s["physics"]["M"], s["theory"]["T_tr"]
    mean = s["theory"]["mean_velocity"]
    d = columns(os.path.join(out, "P_slice.csv"))
    x, P, G = d["V_x"], d["P"], d["P_gaussian"]
    if any(b <= a for a, b in zip(x, x[1:])):
        failures.append("V_x is not increasing")
    for v, g in zip(x, G):
        exact = M / (2 * math.pi * T) * math.exp(-M * ((v - mean[0]) ** 2 + mean[1] ** 2)
                                                 / (2 * T))
        if abs(g - exact) > 1e-13 * M / (2 * math.pi * T):
            failures.append(f"P_gaussian({v}) = {g}, the Gaussian at T_tr is {exact}")
            break
    # The FE error: the trapezoid sum of P against that of the exact Gaussian
    # on the same points, within the run's estimate.
    tol = max(s["P_L1_error"], 1e-12)
    exact_on_points = [M / (2 * math.pi * T) * math.exp(-M * (v - mean[0]) ** 2 / (2 * T))
                       for v in x] if mean == [0, 0] or mean == [0.0, 0.0] else G
    integral, reference = trapezoid(x, P), trapezoid(x, exact_on_points)
    print(f"slice integral {integral!r}, of the exact Gaussian on the same points "
          f"{reference!r}: relative {abs(integral / reference - 1):.3g}, error estimate "
          f"{tol:.3g}")
    if abs(integral / reference - 1) > tol:
        failures.append(f"slice integral {integral} != {reference} within {tol:.3g}")
    # The quadrature: the trapezoid sum of the exact slice against its
    # integral sqrt(M/(2 pi T_tr)), within the trapezoid rule's error bound
    # sum h^3/12 max|G''| (the points are graded, so no spectral accuracy), plus
    # the tails beyond the domain.
    exact = math.sqrt(M / (2 * math.pi * T))
    s2 = T / M

    def g2(v):  # |d^2/dv^2| of the exact slice
        return abs((v * v / s2 - 1) / s2) * M / (2 * math.pi * T) * math.exp(-v * v / (2 * s2))

    bound = sum((b - a) ** 3 / 12 * max(g2(a), g2(b), g2((a + b) / 2),
                                        g2(0) if a < 0 < b else 0)
                for a, b in zip(x, x[1:]))
    tails = exact * math.erfc(min(-x[0], x[-1]) / math.sqrt(2 * s2))
    print(f"trapezoid of the exact slice {reference!r}, its integral {exact!r}: "
          f"{abs(reference - exact):.3g}, bound {bound + tails:.3g}")
    if mean == [0, 0] and abs(reference - exact) > bound + tails + 1e-14 * exact:
        failures.append(f"the slice points do not integrate the exact slice: "
                        f"{reference} != {exact} within {bound + tails:.3g}")
    zero = [p for v, p in zip(x, P) if v == 0]
    if len(zero) != 1:
        failures.append("V_x = 0 is not a slice point")
    else:
        peak = M / (2 * math.pi * T)
        print(f"P(0, 0) = {zero[0]!r}, M/(2 pi T_tr) = {peak!r}, relative "
              f"{abs(zero[0] / peak - 1):.3g}")
        if abs(zero[0] / peak - 1) > tol:
            failures.append(f"P(0, 0) = {zero[0]} != M/(2 pi T_tr) = {peak} within {tol:.3g}")
    return failures


def simpson(x, y):
    """Composite Simpson rule on equally spaced points (an odd number)."""
    h = (x[-1] - x[0]) / (len(x) - 1)
    return h / 3 * (y[0] + y[-1] + 4 * sum(y[1:-1:2]) + 2 * sum(y[2:-1:2]))


def radial(out, s):
    """P_radial.csv, the peak M/(2 pi T_tr) of the theory's Gaussian and the
    largest angular spread (max - min) over the radii, relative to it."""
    r = columns(os.path.join(out, "P_radial.csv"))
    peak = s["physics"]["M"] / (2 * math.pi * s["theory"]["T_tr"])
    spread = max(hi - lo for lo, hi in zip(r["P_min"], r["P_max"])) / peak
    return r, peak, spread


def check_radial(out, s):
    failures = []
    M, T, T_run = s["physics"]["M"], s["theory"]["T_tr"], s["T_tr"]
    tol = max(s["P_L1_error"], 1e-12)
    r, peak, spread = radial(out, s)
    for name, temperature in (("P_gaussian_theory", T), ("P_gaussian_run", T_run)):
        worst = max(abs(g - M / (2 * math.pi * temperature) * math.exp(-M * x * x / (2 * temperature)))
                    for x, g in zip(r["radius"], r[name]))
        if worst > 1e-13 * peak:
            failures.append(f"{name} is not the Gaussian at T = {temperature}: {worst / peak:.3g}")
    worst = max(abs(p - g) for p, g in zip(r["P_mean"], r["P_gaussian_theory"])) / peak
    print(f"radial profile: angular mean against the theory's Gaussian {worst:.3g} of the peak "
          f"(estimate {tol:.3g}), angular spread {spread:.3g} of the peak, "
          f"{len(r['radius'])} radii to {r['radius'][-1] / math.sqrt(T_run / M):.3g} thermal speeds")
    if worst > tol:
        failures.append(f"the angular mean is not the Gaussian at T_tr within {tol:.3g}: {worst:.3g}")
    if spread > 1e-12:
        failures.append(f"angular spread {spread:.3g} of the peak: not isotropic about <V>")
    if r["radius"][0] != 0 or any(b <= a for a, b in zip(r["radius"], r["radius"][1:])):
        failures.append("the radii do not increase from 0")
    m = columns(os.path.join(out, "P_map.csv"))
    mean, centre = s["theory"]["mean_velocity"], s["mean_velocity"]
    # P_map.csv holds 10 significant digits: each number is within
    # u = 5e-10 of itself, relative, and a coordinate's rounding moves the
    # Gaussian by (M/T) |V - mean| u |V| of itself.
    u, worst, bound = 5e-10, 0.0, 0.0
    for x, y, p in zip(m["V_x"], m["V_y"], m["P"]):
        g = peak * math.exp(-M * ((x - mean[0]) ** 2 + (y - mean[1]) ** 2) / (2 * T))
        rounding = g * u * (1 + M / T * (abs(x - mean[0]) * abs(x) + abs(y - mean[1]) * abs(y)))
        worst = max(worst, abs(p - g) / (tol * peak + rounding))
    half = 5 * math.sqrt(T_run / M)
    edges = (min(m["V_x"]) - centre[0], max(m["V_x"]) - centre[0],
             min(m["V_y"]) - centre[1], max(m["V_y"]) - centre[1])
    extent = max(abs(v) for v in m["V_x"] + m["V_y"])
    print(f"map: {len(m['P'])} points, against the Gaussian about the theory's mean: worst "
          f"{worst:.3g} of the bound (the run's estimate + the file's 10 digits); edges about "
          f"<V> {[round(e / half, 12) for e in edges]} x 5 thermal speeds")
    if worst > 1:
        failures.append("P_map is not the Gaussian about the theory's mean within the "
                        "estimate and the file's precision")
    if any(abs(abs(e) / half - 1) > 2 * u * (extent + abs(e)) / half for e in edges):
        failures.append("the map does not span 5 thermal speeds around <V>")
    return failures


def refined_scene(scene, degree, work):
    """\p scene with Discretization/Element degree = \p degree (includes made
    absolute), written into \p work."""
    base = os.path.dirname(os.path.abspath(scene))
    lines = []
    for line in open(scene):
        if line.strip().startswith("include "):
            line = "include " + os.path.join(base, line.strip()[len("include "):].strip()) + "\n"
        lines.append(line)
    lines += ["subsection Discretization\n", f"  set Element degree = {degree}\n", "end\n"]
    path = os.path.join(work, "refined.prm")
    with open(path, "w") as f:
        f.writelines(lines)
    return path


def check_spread(out, s, isotropic, granbath, scene, work):
    """The angular spread of P_radial.csv on the scene's mesh and with one
    element degree more: discretisation error (isotropic: it falls by more
    than 4 under the refinement) or the operator's anisotropy (it stays, to
    within a tenth of itself under the refinement); and the angular mean's
    mass on both."""
    failures = []
    fine_out = os.path.join(work, "fine")
    r = run(granbath, refined_scene(scene, s["degree"] + 1, work), fine_out)
    if r.returncode != 0:
        return [f"the refined run exited {r.returncode}: {r.stderr}"]
    spreads = []
    for label, directory in (("Q" + str(s["degree"]), out), ("Q" + str(s["degree"] + 1), fine_out)):
        run_summary = summary(directory)
        M, T_run = run_summary["physics"]["M"], run_summary["T_tr"]
        tol = max(run_summary["P_L1_error"], 1e-12)
        radii, peak, spread = radial(directory, run_summary)
        x = radii["radius"]
        mass = simpson(x, [2 * math.pi * a * p for a, p in zip(x, radii["P_mean"])])
        # The rule's own error, on the Gaussian at the run's T_tr, and the
        # mass beyond the last radius: that Gaussian's, or, for a heavier
        # tail (the Kramers-Moyal power laws), 2 pi R^2 P(R)/(q - 2) with q
        # the local decay exponent -d ln P/d ln r of P_mean at the last two
        # radii (exact for a power law; for a Gaussian it is the Gaussian
        # tail to O(1/q)). The larger of the two.
        gaussian_tail = math.exp(-M * x[-1] ** 2 / (2 * T_run))
        tail = gaussian_tail
        p1, p2 = radii["P_mean"][-2], radii["P_mean"][-1]
        if p1 > 0 and p2 > 0 and p2 < p1:
            q = -math.log(p2 / p1) / math.log(x[-1] / x[-2])
            if q > 2:
                tail = max(tail, 2 * math.pi * x[-1] ** 2 * p2 / (q - 2))
        rule = abs(simpson(x, [2 * math.pi * a * g for a, g in zip(x, radii["P_gaussian_run"])])
                   - (1 - gaussian_tail))
        print(f"{label}: angular spread {spread:.3g} of the peak; 2 pi int r P_mean dr = "
              f"{mass!r} (P_L1_error {tol:.3g}, rule error {rule:.3g}, tail {tail:.3g})")
        if abs(mass - 1) > tol + rule + tail:
            failures.append(f"{label}: the angular mean's mass {mass} is not 1 within "
                            f"{tol + rule + tail:.3g}")
        spreads.append(spread)
    coarse, fine = spreads
    if isotropic and not fine < coarse / 4:
        failures.append(f"the angular spread does not fall with the refinement: {coarse:.3g} -> "
                        f"{fine:.3g} (an isotropic state's spread is discretisation error)")
    if not isotropic and not abs(fine - coarse) < coarse / 10:
        failures.append(f"the angular spread changes with the refinement: {coarse:.3g} -> "
                        f"{fine:.3g} (an anisotropic state's spread is physics)")
    return failures


def check_evolve(out, s):
    failures = []
    M, Tb, tau = s["physics"]["M"], s["physics"]["T_b"], s["theory"]["relaxation_time"]
    T0 = parameter(out, "Initial condition", "Temperature")
    ts = columns(os.path.join(out, "timeseries.csv"))
    t_end = ts["t_relaxation"][-1]
    T_end = Tb + (T0 - Tb) * math.exp(-2 * t_end)
    d = columns(os.path.join(out, "P_slice.csv"))
    tol = max(s["P_L1_error"], 1e-12)
    for name, T in (("P_initial", T0), ("P", T_end)):
        peak = M / (2 * math.pi * T)
        worst = max(abs(p - peak * math.exp(-M * v * v / (2 * T))) for v, p in zip(d["V_x"], d[name]))
        print(f"{name}: max deviation from the Gaussian at T = {T:.6g}: "
              f"{worst / peak:.3g} of the peak (estimate {tol:.3g})")
        if worst > tol * peak:
            failures.append(f"{name} is not the Gaussian at T = {T} within {tol:.3g}")
    exact = [Tb + (T0 - Tb) * math.exp(-2 * t) for t in ts["t_relaxation"]]
    worst = max(abs(a - b) for a, b in zip(ts["T_tr"], exact))
    print(f"T_tr(t) against the exact relaxation: max deviation {worst:.3g}, T_tr_error "
          f"{s['T_tr_error']:.3g}, at t_end {abs(ts['T_tr'][-1] - exact[-1]):.3g}")
    if abs(ts["T_tr"][-1] - exact[-1]) > max(s["T_tr_error"], 1e-12):
        failures.append("T_tr(t_end) is not the exact relaxation within T_tr_error")
    if s["T_tr"] != ts["T_tr"][-1]:
        failures.append("summary T_tr is not the last timeseries row")
    return failures


def gaussian_bin(vx, vy, width, T, M, mean):
    """Average of the Maxwellian at T over the square bin centred at (vx, vy)."""
    s = math.sqrt(2 * T / M)

    def axis(c, m):
        return (math.erf((c + width / 2 - m) / s) - math.erf((c - width / 2 - m) / s)) / 2

    return axis(vx, mean[0]) * axis(vy, mean[1]) / (width * width)


def check_monte_carlo(out, s):
    failures = []
    M, T = s["physics"]["M"], s["T_tr"]
    mean = s["mean_velocity"]
    h = columns(os.path.join(out, "histogram.csv"))
    xs = sorted(set(h["vx"]))
    width = xs[1] - xs[0]
    total = sum(h["density"]) * width * width
    outside = s.get("histogram_outside_fraction")
    if outside is not None and abs(total + outside - 1) > 1e-12:
        failures.append(f"histogram mass {total} + outside {outside} != 1")
    chi2, n = 0.0, 0
    for vx, vy, rho, err in zip(h["vx"], h["vy"], h["density"], h["stderr"]):
        if err > 0 and rho > 0:
            chi2 += ((rho - gaussian_bin(vx, vy, width, T, M, mean)) / err) ** 2
            n += 1
    print(f"histogram: chi^2 per bin {chi2 / n:.3f} over {n} bins against the Gaussian "
          f"at the measured T_tr = {T:.6g}")
    if n < 100 or chi2 / n > 1.5:
        failures.append(f"histogram is not the Gaussian at T_tr: chi^2/bin {chi2 / n:.3f}")
    c = columns(os.path.join(out, "autocorrelation.csv"))
    tau = s["theory"]["relaxation_time"]
    C0 = c["C"][0]
    worst, n_lags = 0.0, 0
    for t, C, err in zip(c["t"], c["C"], c["stderr"]):
        if t > 3 * tau:
            break
        z = abs(C / C0 - math.exp(-t / tau)) / max(err / C0, 1e-300) if t > 0 else 0
        worst, n_lags = max(worst, z), n_lags + 1
    print(f"C(t)/C(0) against exp(-t/tau) up to 3 tau: {n_lags} lags, worst "
          f"{worst:.2f} standard errors")
    if n_lags < 10 or worst > 4:
        failures.append(f"C(t)/C(0) is not exp(-t/tau): {worst:.2f} standard errors")
    return failures


def main():
    granbath, case, scene = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
    png = sys.argv[4] if len(sys.argv) > 4 else None
    work = tempfile.mkdtemp(prefix="granbath-plots-")
    out = os.path.join(work, "out")
    env = dict(os.environ)
    if case == "nomatplotlib":
        # Python without its site directories: no matplotlib, for sure.
        wrapper = os.path.join(work, "python-without-matplotlib")
        with open(wrapper, "w") as f:
            f.write('#!/bin/sh\nexec /usr/bin/python3 -S "$@"\n')
        os.chmod(wrapper, 0o755)
        env["GRANBATH_PYTHON"] = wrapper
    r = run(granbath, scene, out, env)
    sys.stdout.write(r.stdout)
    sys.stderr.write(r.stderr)
    if r.returncode != 0:
        print(f"FAIL: exit {r.returncode}")
        return 1
    s = summary(out)
    failures = []
    if case == "png":
        failures = check_png(out, s, png, r.stderr)
    elif case == "compare-range":
        failures = check_png(out, s, png, r.stderr) + check_compare_range(out, s)
    elif case == "slice-range":
        failures = check_png(out, s, png, r.stderr) + check_slice_range(out, s)
        with open(os.path.join(out, "stationary.axes.json")) as f:
            lo, hi = json.load(f)[3]["xlim"]
        v_s = math.sqrt(s["theory"]["T_tr"] / s["physics"]["M"])
        mesh = max(abs(x) for x in columns(os.path.join(out, "P_slice.csv"))["V_x"]) / v_s
        if mesh < 10 * (hi - lo) / 2:
            failures.append(f"the mesh spans only {mesh:.3g}: the scene does not test the range")
    elif case == "evolve-range":
        failures = check_png(out, s, png, r.stderr) + check_evolve_range(out, s)
    elif case == "stationary":
        failures = check_stationary(out, s)
    elif case == "radial":
        failures = check_radial(out, s)
    elif case in ("isotropic", "anisotropic"):
        failures = check_spread(out, s, case == "isotropic", granbath, scene, work)
        failures += check_slice_range(out, s)
    elif case == "evolve":
        failures = check_evolve(out, s)
    elif case == "monte-carlo":
        failures = check_monte_carlo(out, s)
    elif case == "off":
        if pngs(out):
            failures.append(f"PNG written with Output/Plot = false: {pngs(out)}")
        if s.get("plot") != "skipped: Output/Plot = false":
            failures.append(f"plot = {s.get('plot')!r}")
        if not os.path.isfile(os.path.join(out, "P_slice.csv")):
            failures.append("P_slice.csv missing")
        if "warning" in r.stderr:
            failures.append("a warning: " + r.stderr)
    elif case == "nomatplotlib":
        if pngs(out):
            failures.append(f"PNG written without matplotlib: {pngs(out)}")
        plot = s.get("plot", "")
        if not plot.startswith("skipped: ") or "matplotlib" not in plot:
            failures.append(f"plot = {plot!r}, expected 'skipped: ...matplotlib...'")
        lines = [l for l in r.stderr.splitlines() if "warning: no " + png in l]
        if len(lines) != 1 or len(r.stderr.strip().splitlines()) != 1:
            failures.append(f"expected one line 'warning: no {png}' on stderr: {r.stderr!r}")
        if not any(w.startswith("no " + png) for w in s["warnings"]):
            failures.append("the warning is not in summary.json")
        for name in ("summary.json", "parameters.prm"):
            if not os.path.isfile(os.path.join(out, name)):
                failures.append(name + " missing")
    else:
        failures.append(f"unknown case {case}")
    for f in failures:
        print("FAIL:", f)
    if not failures:
        print(f"PASS: {case}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
