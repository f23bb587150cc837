#!/usr/bin/python3
"""The stability suite (docs/stability.md): granbath at the edges of the
parameter space, and property-based fuzzing of valid and invalid scenes.

Every case is a scene written from the paper's Fig. 1 setting with a few
entries changed. A case must either finish and hold the invariants below, or,
where the scene is meant to be refused, fail with a clear error. Anything else
(a crash, a timeout, a raw library message, a NaN) is a failure.

Invariants of a finished run
  FE (stationary, evolve):
    - summary.json's T_tr, a2, mass, min_P, max_P and mean velocity are finite,
      and no data file holds a nan or inf;
    - mass: |mass - 1| <= 1e-12 (stationary) or the drift <= 1e-12 per
      relaxation time (evolve, at least 1e-12);
    - positivity: min P >= -1e-8 max P at every output time (both of that time);
    - the energy balance where no exact state is known (kramers-moyal): the
      stationary state's sum of the effects' energy rates is at most 1e-8 of
      the sum of their magnitudes (docs/physics.md, "Exact facts");
    - the error estimate, where the case asks for it (long horizons): it
      exists (no error_estimate_missing) and, where an exact T_tr is known,
      T_tr_error bounds |T_tr - exact|;
    - the exact answer where one exists, to the case's stated tolerance: the
      Langevin theory for the langevin gas model (any M), T_tr = T_b for
      alpha = 1 with the full operator (boltzmann, the Monte Carlo), the
      no-bath Maxwellian T_tr = (1+alpha) M T_g/(2M + (1-alpha) m)
      (docs/physics.md, "Exact facts").
  Monte Carlo: finite values, 0 bound violations, and the exact T_tr (where
  one exists) within 4 standard errors.
A clear error: exit status 1, exactly one line on stderr, starting
"granbath: error in", no stack trace, and no output directory left behind.

Usage:
  stability.py GRANBATH matrix GROUP     one group of the extremes matrix
  stability.py GRANBATH fuzz-valid N SEED
  stability.py GRANBATH fuzz-invalid N SEED
  stability.py GRANBATH fuzz-long N SEED   long horizons (End time 10 to 1e4
                                   relaxation times, Output interval up to End
                                   time) with Error estimate = on, every gas
                                   model; part of `long`
  stability.py GRANBATH fuzz-valid-kinds N SEED KINDS   (the long sweep's valid
                                   draws, kept to the comma-separated KINDS)
  stability.py GRANBATH long [N [KINDS]] every matrix group and N (default
                                         2000) fuzz scenes of each kind; prints
                                         the counts for docs/stability.md.
                                         KINDS (comma-separated, e.g.
                                         langevin-stationary,monte-carlo) keeps
                                         only those valid kinds of the same N
                                         draws (the scenes do not change)
Environment: STABILITY_JOBS=2 runs two scenes at a time.
  stability.py GRANBATH list             the matrix groups and their cases
"""
import concurrent.futures
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

PAPER_PHYSICS = {
    "Dimension": "2",
    "Gas particle mass": "1",
    "Gas particle radius": "0.01",
    "Intruder radius": "0.01",
    "Restitution coefficient": "0.8",
    "Packing fraction": "0.00785",
    "Bath temperature": "1",
    "Bath drag": "0.1",
    "Intruder mass": "100",
}


class Case:
    """One scene: task, entries by (subsection, name), and what must happen."""

    def __init__(self, name, task, entries, expect="ok", exact=None, tolerance=None,
                 timeout=300, known=None, initial_T_tr=None, estimate=False,
                 energy_balance=False):
        self.name, self.task, self.entries = name, task, dict(entries)
        self.initial_T_tr = initial_T_tr  # the start's exact T_tr ("langevin-moments")
        # An open failure: the reason and the issue that tracks it. The default
        # suite skips it; the long sweep runs it and counts it apart.
        self.known = known
        self.expect = expect          # "ok" | "error" | "ok-or-error"
        # "langevin" | "langevin-transient" | "langevin-moments" | "maxwell-bath" |
        # "maxwell-no-bath"
        self.exact = exact
        self.tolerance = tolerance    # relative tolerance of the exact T_tr
        self.timeout = timeout
        self.estimate = estimate              # the error estimate must exist and bound
        self.energy_balance = energy_balance  # check the stationary energy balance

    def text(self):
        sections = {"Physics": dict(PAPER_PHYSICS)}
        for (sub, key), value in self.entries.items():
            sections.setdefault(sub, {})[key] = value
        lines = [f"# stability case {self.name}", f"set Task = {self.task}"]
        for sub, values in sections.items():
            if sub == "":
                lines += [f"set {k} = {v}" for k, v in values.items()]
                continue
            lines.append(f"subsection {sub}")
            lines += [f"  set {k} = {v}" for k, v in values.items()]
            lines.append("end")
        return "\n".join(lines) + "\n"

    def value(self, sub, key):
        if (sub, key) in self.entries:
            return self.entries[(sub, key)]
        return PAPER_PHYSICS.get(key) if sub == "Physics" else None


BOX = "(abs(vx) < 0.1 && abs(vy) < 0.1) ? 1 : 0"


def physics(**kw):
    names = {"M": "Intruder mass", "alpha": "Restitution coefficient",
             "gamma_b": "Bath drag", "phi": "Packing fraction", "T_b": "Bath temperature",
             "u": "Gas mean velocity", "d": "Dimension"}
    return {("Physics", names[k]): str(v) for k, v in kw.items()}


def effects(gas, bath=True):
    return {("Effects", "Gas model"): gas, ("Effects", "Bath"): "true" if bath else "false"}


def evolve(end_time, **initial):
    # The suite checks the answer's invariants; the error estimate (a second,
    # 100x tighter integration: docs/accuracy.md) has tests of its own, and
    # would triple the cost of the long runs here.
    e = {("Time stepping", "End time"): str(end_time),
         ("Time stepping", "Output interval"): str(end_time / 4),
         ("Accuracy", "Error estimate"): "off"}
    names = {"T": "Temperature", "mean": "Mean velocity", "type": "Type",
             "expression": "Function expression", "constants": "Function constants"}
    for k, v in initial.items():
        e[("Initial condition", names[k])] = str(v)
    return e


def monte_carlo(walkers=4000, measured=20):
    # Burn-in: the walkers start at T_b, up to 1e4 times T_tr in the fuzzed
    # scenes (no bath, alpha = 0); the excess decays as e^{-2t}, so 20
    # relaxation times leave 4e-18 of it (5 left 5e-5, 9 standard errors).
    return {("Monte Carlo", "Walkers"): str(walkers),
            ("Monte Carlo", "Burn-in relaxation times"): "20",
            ("Monte Carlo", "Measurement relaxation times"): str(measured)}


def matrix():
    """The extremes, one group per ctest test (a few tens of seconds each)."""
    g = {}
    # The Langevin gas model is an Ornstein-Uhlenbeck process at every
    # parameter: its stationary state is the Langevin theory's Gaussian.
    g["langevin_stationary"] = [
        Case(f"langevin_stationary_{k}", "stationary", {**effects("langevin"), **p},
             exact="langevin", tolerance=1e-6)
        for k, p in [("M0.5", physics(M=0.5)), ("M1", physics(M=1)), ("M1.2", physics(M=1.2)),
                     ("M1e3", physics(M=1e3)), ("M1e4", physics(M=1e4)),
                     ("M1e8", physics(M=1e8)), ("alpha0", physics(alpha=0)),
                     ("alpha0.05", physics(alpha=0.05)), ("alpha1", physics(alpha=1)),
                     ("gamma_b1e-4", physics(gamma_b=1e-4)),
                     ("gamma_b1e-2", physics(gamma_b=1e-2)),
                     ("gamma_b1e2", physics(gamma_b=1e2)),
                     ("gamma_b1e4", physics(gamma_b=1e4)), ("phi1e-6", physics(phi=1e-6)),
                     ("phi0.5", physics(phi=0.5)), ("phi0.7", physics(phi=0.7)),
                     ("phi0.9", physics(phi=0.9)), ("T_b1e-3", physics(T_b=1e-3)),
                     ("T_b1e3", physics(T_b=1e3))]]
    # Starts far from equilibrium (the exact OU transient is known, L1_exact).
    g["langevin_evolve"] = [
        # On stage meshes with their own Gaussian weights (docs/stability.md,
        # "Positivity far from the stationary state"): min P / max P was
        # -3.8e-8 (hot) and -1.2e-7 (offset) on the density unknown.
        Case("langevin_evolve_hot", "evolve",
             {**effects("langevin"), **evolve(3, T=50)}, exact="langevin-transient"),
        Case("langevin_evolve_offset30", "evolve",
             {**effects("langevin"), **evolve(3, T=0.46, mean="2.03, 0")},
             exact="langevin-transient"),
        # A box start |vx|, |vy| < a: its projection overshoots (Gibbs) and is
        # limited to P >= 0 with its mass (solver/positive_projection.h). On the
        # default mesh (the box spans 2.6 cells) T_tr(0) is 8% off the box's
        # M a^2/3 and the run warns; on 2 cells per thermal speed 0.1%, and the
        # Ornstein-Uhlenbeck moments T(t) = T_st + (T0 - T_st) e^{-2t} hold
        # for any start: the exact answer at every output time.
        Case("langevin_evolve_discontinuous", "evolve",
             {**effects("langevin"), **evolve(2, type="function", expression=BOX)}),
        Case("langevin_evolve_discontinuous_resolved", "evolve",
             {**effects("langevin"), **evolve(2, type="function", expression=BOX),
              ("Mesh", "Cells per thermal speed"): "2"},
             exact="langevin-moments", tolerance=2e-3, initial_T_tr=100 * 0.1**2 / 3),
        Case("langevin_evolve_1e4_relaxation_times", "evolve",
             {**effects("langevin"), **physics(M=1), **evolve(1e4, T=0.5)}, timeout=900),
        # The same with ARKODE's PID and outputs every 5000 relaxation times:
        # without Time stepping/Maximum step the steps grew to hundreds of
        # relaxation times and ARKODE stopped at t = 9120 on repeated
        # error-test failures (docs/stability.md, "Long runs").
        Case("langevin_evolve_1e4_pid_outputs_5000", "evolve",
             {**effects("langevin"), **physics(M=1), **evolve(1e4, T=0.5),
              ("Time stepping", "Output interval"): "5000",
              ("Time stepping", "Step controller"): "pid"}, timeout=900),
        # Every default but the horizon, the error estimate on (auto): its
        # replay stopped at t = 127 in ARKODE and the run was lost (issue 31;
        # docs/accuracy.md "Long horizons").
        Case("langevin_evolve_M100_1e4_estimate", "evolve",
             {**effects("langevin"), ("Time stepping", "End time"): "10000",
              ("Time stepping", "Output interval"): "1000"},
             exact="langevin", tolerance=1e-9, estimate=True, timeout=900),
        # The static mesh's own Gaussian weight (was -4.2e-8 on the density).
        Case("langevin_evolve_M1e8", "evolve", {**effects("langevin"), **physics(M=1e8),
                                                **evolve(2, T=0.6)},
             exact="langevin-transient"),
    ]
    # Exact-coefficient KM-2: no exact state, but conservation, positivity,
    # and the energy balance (docs/physics.md) at the edges. With the density
    # unknown the graded cells beyond the 5-speed core undershot a
    # Gaussian-like tail by about -5e-8 max P (M >= 20); the profile ratio
    # (Discretization/Unknown, kramers-moyal's auto since 2026-12-20) carries
    # the tail in its weight (docs/stability.md).
    g["kramers_moyal"] = [
        Case(f"kramers_moyal_{k}", "stationary", {**effects("kramers-moyal"), **p},
             expect=expect, energy_balance=True)
        for k, p, expect in [("M1e3", physics(M=1e3), "ok"), ("M1e4", physics(M=1e4), "ok"),
                             ("M1e8", physics(M=1e8), "ok"), ("alpha0", physics(alpha=0), "ok"),
                             ("alpha1", physics(alpha=1), "ok"),
                             ("gamma_b1e2", physics(gamma_b=1e2), "ok"),
                             ("phi0.7", physics(phi=0.7), "ok"),
                             ("T_b1e3", physics(T_b=1e3), "ok")]]
    # The full linear Boltzmann operator: Maxwellian exact states.
    g["boltzmann"] = [
        Case("boltzmann_alpha1_M5", "stationary",
             {**effects("boltzmann"), **physics(M=5, alpha=1)}, exact="maxwell-bath",
             tolerance=1e-7),
        Case("boltzmann_no_bath_M2", "stationary",
             {**effects("boltzmann", bath=False), **physics(M=2)},
             exact="maxwell-no-bath", tolerance=1e-7),
        Case("boltzmann_alpha0_M5", "stationary", {**effects("boltzmann"), **physics(M=5, alpha=0)}),
        Case("boltzmann_phi0.7_M5", "stationary",
             {**effects("boltzmann"), **physics(M=5, phi=0.7)}),
    ]
    g["monte_carlo"] = [
        Case("mc_alpha1_M1.2", "monte-carlo", {**physics(M=1.2, alpha=1), **monte_carlo()},
             exact="maxwell-bath"),
        Case("mc_no_bath_M0.5", "monte-carlo",
             {**effects("langevin", bath=False), **physics(M=0.5), **monte_carlo()},
             exact="maxwell-no-bath"),
        Case("mc_alpha0", "monte-carlo", {**physics(M=5, alpha=0), **monte_carlo()}),
        Case("mc_gamma_b1e-4", "monte-carlo", {**physics(M=5, gamma_b=1e-4), **monte_carlo()}),
        Case("mc_phi0.7", "monte-carlo", {**physics(M=5, phi=0.7), **monte_carlo()}),
        Case("mc_M0.1", "monte-carlo", {**physics(M=0.1), **monte_carlo()}),
    ]
    # Hard spheres (d = 3): the Monte Carlo at the same extremes, a volume
    # fraction near random close packing, and the FE tasks and a packing past
    # it refused with one line.
    g["monte_carlo_3d"] = [
        Case("mc3d_alpha1_M1.2", "monte-carlo",
             {**physics(d=3, M=1.2, alpha=1, phi=0.01), **monte_carlo()}, exact="maxwell-bath"),
        Case("mc3d_no_bath_M0.5", "monte-carlo",
             {**effects("langevin", bath=False), **physics(d=3, M=0.5, phi=0.01),
              **monte_carlo()}, exact="maxwell-no-bath"),
        Case("mc3d_alpha0", "monte-carlo", {**physics(d=3, M=5, alpha=0), **monte_carlo()}),
        Case("mc3d_gamma_b1e-4", "monte-carlo",
             {**physics(d=3, M=5, gamma_b=1e-4), **monte_carlo()}),
        Case("mc3d_phi0.6", "monte-carlo", {**physics(d=3, M=5, phi=0.6), **monte_carlo()}),
        Case("mc3d_M0.1", "monte-carlo", {**physics(d=3, M=0.1), **monte_carlo()}),
        Case("mc3d_u_no_bath", "monte-carlo",
             {**effects("langevin", bath=False),
              **physics(d=3, M=2, phi=0.01, u="0.3, -0.2, 0.1"), **monte_carlo()},
             exact="maxwell-no-bath"),
        Case("stationary3d_refused", "stationary", {**physics(d=3)}, expect="error"),
        Case("mc3d_phi0.65_refused", "monte-carlo", {**physics(d=3, phi=0.65)},
             expect="error"),
    ]
    return g


# ---------------------------------------------------------------------------
# Running and checking one case

def finite(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def exact_T_tr(case, summary):
    """The exact T_tr at the end of the run, or None where it is unknown.

    A stationary value is exact at the end of an evolve only once the
    transient has decayed. The Langevin gas from a Gaussian start relaxes as
    the Ornstein-Uhlenbeck transient T(t) = T_st + (T0 - T_st) e^{-2t} (t in
    relaxation times), which is used. The collision operator's transient has
    no closed form: its stationary value counts only where granbath's own
    estimate found the run relaxed (error_estimate.relaxed). Before that it
    is not the answer: fuzz-long draw 11 of seed 20261224 (boltzmann, elastic,
    M = 2.77, from T0 = 75.17 to T_b = 95.5855) ends 1.05e-6 short of T_b at
    t = 14.05, its deficit falling from 20.4 at t = 0 and 3.9e-3 at 7.02, a
    relaxation at 1.2 per relaxation time (docs/stability.md)."""
    stationary = exact_stationary_T_tr(case, summary)
    if case.task != "evolve" or stationary is None:
        return stationary
    if case.exact == "langevin":
        if case.value("Initial condition", "Type") not in (None, "gaussian"):
            return None
        T0 = float(case.value("Initial condition", "Temperature") or 2)
        t = float(case.value("Time stepping", "End time"))
        return stationary + (T0 - stationary) * math.exp(-2 * t)
    relaxed = (summary.get("error_estimate") or {}).get("relaxed", False)
    return stationary if relaxed else None


def exact_stationary_T_tr(case, summary):
    alpha = float(case.value("Physics", "Restitution coefficient"))
    M = float(case.value("Physics", "Intruder mass"))
    m = float(case.value("Physics", "Gas particle mass"))
    T_b = float(case.value("Physics", "Bath temperature"))
    if case.exact == "langevin":
        return summary["theory"]["T_tr"]
    if case.exact == "maxwell-bath":
        return T_b
    if case.exact == "maxwell-no-bath":
        T_g = summary["theory"]["T_g"]
        return (1 + alpha) * M * T_g / (2 * M + (1 - alpha) * m)
    return None


def check_fe(case, out, summary, problems):
    for key in ("T_tr", "a2", "mass", "min_P", "max_P"):
        if not finite(summary.get(key)):
            problems.append(f"{key} = {summary.get(key)} is not a finite number")
    if not all(finite(v) for v in summary.get("mean_velocity", [None])):
        problems.append(f"mean_velocity = {summary.get('mean_velocity')}")
    if problems:
        return
    rows = []
    with open(os.path.join(out, "timeseries.csv")) as f:
        header = f.readline().strip().split(",")
        for line in f:
            rows.append(dict(zip(header, line.strip().split(","))))
    t_end = summary.get("t_end")
    if case.task == "stationary":
        if abs(summary["mass"] - 1) > 1e-12:
            problems.append(f"mass {summary['mass']!r} is not 1 to 1e-12")
    else:
        relax = max(1.0, float(case.value("Time stepping", "End time")))
        if summary["mass_drift"] > 1e-12 * relax:
            problems.append(f"mass drift {summary['mass_drift']:.3g} > 1e-12 per relaxation "
                            f"time over {relax:g}")
    for r in rows:
        min_P, max_P = float(r["min_P"]), float(r["max_P"])
        if min_P < -1e-8 * max_P:
            problems.append(f"min P = {min_P:.3g} < -1e-8 max P (max P = {max_P:.3g}) at "
                            f"t = {r.get('t_relaxation', '?')}")
            break
    if case.energy_balance and not abs(summary["energy_balance_relative"]) <= 1e-8:
        problems.append(f"energy balance {summary['energy_balance_relative']:.3g} of its "
                        f"terms' magnitudes, not 0 to 1e-8")
    T_exact = exact_T_tr(case, summary)
    if case.estimate:
        if summary.get("error_estimate") is None or summary.get("error_estimate_missing"):
            problems.append(f"no error estimate: {summary.get('error_estimate_missing')}")
        elif T_exact is not None and summary["T_tr_error"] < abs(summary["T_tr"] - T_exact):
            problems.append(f"T_tr_error {summary['T_tr_error']:.3g} does not bound "
                            f"|T_tr - exact| = {abs(summary['T_tr'] - T_exact):.3g}")
    if T_exact is not None and abs(summary["T_tr"] / T_exact - 1) > case.tolerance:
        problems.append(f"T_tr = {summary['T_tr']!r}, exact {T_exact!r}: relative error "
                        f"{summary['T_tr'] / T_exact - 1:.3g} > {case.tolerance:g}")
    if case.exact == "langevin" and abs(summary["a2"]) > 1e-6:
        problems.append(f"a2 = {summary['a2']:.3g}, exact 0")
    if case.exact == "langevin-moments":
        # The Ornstein-Uhlenbeck second moment from any start, at every output
        # time: T(t) = T_st + (T0 - T_st) e^{-2 t}, t in relaxation times.
        T_st, T0 = summary["theory"]["T_tr"], case.initial_T_tr
        for r in rows:
            t = float(r["t_relaxation"])
            T_ex = T_st + (T0 - T_st) * math.exp(-2 * t)
            if abs(float(r["T_tr"]) / T_ex - 1) > case.tolerance:
                problems.append(f"T_tr({t:g}) = {r['T_tr']}, exact {T_ex:.10g}: relative "
                                f"error {float(r['T_tr']) / T_ex - 1:.3g} > {case.tolerance:g}")
    if case.exact == "langevin-transient":
        # Relative L2 distance to the exact Gaussian transient at every output time.
        worst = max(float(r["L2_exact_relative"]) for r in rows)
        if not worst <= 1e-3:
            problems.append(f"L2 distance to the exact transient {worst:.3g} > 1e-3")


def check_mc(case, summary, problems):
    for key in ("T_tr", "T_tr_stderr", "a2", "a2_stderr"):
        if not finite(summary.get(key)):
            problems.append(f"{key} = {summary.get(key)} is not a finite number")
    if problems:
        return
    if summary["bound_violations"] != 0:
        problems.append(f"{summary['bound_violations']} bound violations")
    T_exact = exact_T_tr(case, summary)
    if T_exact is not None:
        z = (summary["T_tr"] - T_exact) / summary["T_tr_stderr"]
        if abs(z) > 4:
            problems.append(f"T_tr = {summary['T_tr']:.6g} +- {summary['T_tr_stderr']:.2g}, "
                            f"exact {T_exact:.6g}: {z:.1f} standard errors")


def data_files_finite(case, out, problems):
    """Every number of every data file is finite. JSON cannot hold NaN (the
    writer puts null for an absent value), so a NaN or Infinity token there is
    a bug; in a CSV every field must parse as a finite float, except the time
    columns of a stationary solve, whose one row is t = inf by definition."""
    for name in sorted(os.listdir(out)):
        path = os.path.join(out, name)
        if name.endswith(".json"):
            with open(path) as f:
                text = f.read()
            for bad in ("NaN", "Infinity"):
                if bad in text:
                    problems.append(f"{name} holds {bad}")
        elif name.endswith(".csv"):
            with open(path) as f:
                header = f.readline().strip().split(",")
                for n, line in enumerate(f, 2):
                    for key, field in zip(header, line.strip().split(",")):
                        if case.task == "stationary" and key in ("t", "t_relaxation"):
                            continue
                        try:
                            ok = math.isfinite(float(field))
                        except ValueError:
                            ok = True  # a label, not a number
                        if not ok:
                            problems.append(f"{name} line {n}: {key} = {field}")
                            return


def clear_error(run, out):
    # Lines as a terminal shows them: split at newlines only, and no other
    # control character may reach the terminal.
    lines = [l for l in run.stderr.split("\n") if l.strip()]
    problems = []
    if any(ord(c) < 0x20 and c != "\n" or 0x7f <= ord(c) < 0xa0 for c in run.stderr):
        problems.append(f"control characters on stderr: {run.stderr[:400]!r}")
    if run.returncode != 1:
        problems.append(f"exit status {run.returncode}, not 1")
    errors = [l for l in lines if not l.startswith("granbath: warning:")]
    if len(errors) != 1 or not errors[0].startswith("granbath: error in"):
        problems.append(f"stderr is not one 'granbath: error in' line: {run.stderr[:400]!r}")
    if "tacktrace" in run.stderr:
        problems.append("a stack trace")
    if os.path.exists(out):
        problems.append("an output directory was left behind")
    return problems


def run_case(granbath, case, work):
    """Returns (outcome, problems, seconds): outcome 'ok', 'error' or 'fail'."""
    scene = os.path.join(work, case.name + ".prm")
    out = os.path.join(work, case.name + ".out")
    with open(scene, "w") as f:
        f.write(case.text())
    start = time.time()
    try:
        run = subprocess.run([granbath, scene, "--output", out], capture_output=True,
                             text=True, errors="replace", timeout=case.timeout, cwd=work)
    except subprocess.TimeoutExpired:
        return "fail", [f"no answer within {case.timeout} s"], time.time() - start
    seconds = time.time() - start
    problems = []
    if run.returncode != 0:
        problems = clear_error(run, out)
        outcome = "error" if not problems else "fail"
        if outcome == "error" and case.expect == "ok":
            outcome, problems = "fail", [f"unexpected clear error: {run.stderr.strip()}"]
        return outcome, problems, seconds
    if case.expect == "error":
        return "fail", ["finished, but a clear error was expected"], seconds
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    data_files_finite(case, out, problems)
    if case.task == "monte-carlo":
        check_mc(case, summary, problems)
    else:
        check_fe(case, out, summary, problems)
    shutil.rmtree(out, ignore_errors=True)
    return ("ok" if not problems else "fail"), problems, seconds


def run_cases(granbath, cases, quiet=False):
    """Runs the cases, STABILITY_JOBS (default 1) at a time; the cases have
    distinct names, so their scenes and outputs do not collide."""
    work = tempfile.mkdtemp(prefix="granbath-stability-")
    counts = {"ok": 0, "error": 0, "fail": 0}
    jobs = int(os.environ.get("STABILITY_JOBS", "1"))
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(run_case, granbath, case, work): case for case in cases}
            for future in concurrent.futures.as_completed(futures):
                case = futures[future]
                outcome, problems, seconds = future.result()
                counts[outcome] += 1
                if not quiet or outcome == "fail":
                    print(f"{outcome:5s} {seconds:6.1f} s  {case.name}")
                    for p in problems:
                        print(f"        {p}")
                    if outcome == "fail":
                        print("        scene:\n" + "".join("          " + l + "\n"
                                                        for l in case.text().splitlines()))
                sys.stdout.flush()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{len(cases)} scenes: {counts['ok']} finished with the invariants, "
          f"{counts['error']} clear errors, {counts['fail']} anything else")
    return counts


# ---------------------------------------------------------------------------
# Fuzzing

def log_uniform(rng, lo, hi):
    return math.exp(rng.uniform(math.log(lo), math.log(hi)))


def fuzz_valid(rng, index, heavy=False):
    """A random valid scene across the ranges of docs/stability.md. The
    stationary FE solves span the whole range; the costlier tasks (evolve, the
    Monte Carlo) are kept to scenes that take seconds; the jump kernel
    (boltzmann, about 17 s a scene) only with heavy (the long sweep). Evolve
    starts within a factor 5 of T_b: starts far from equilibrium are the
    matrix's cases (docs/stability.md)."""
    kinds = (["langevin-stationary", "langevin-stationary", "monte-carlo", "langevin-evolve",
              "kramers-moyal", "boltzmann"] if heavy else
             ["langevin-stationary", "langevin-stationary", "monte-carlo", "kramers-moyal",
              "langevin-evolve"])
    # boltzmann takes about 17 s a scene: drawn only in the long sweep, whose
    # counts say so. (kramers-moyal joined the default draws on 2026-12-20
    # with the profile ratio, langevin-evolve on 2026-12-22 with the narrowing
    # stages one degree higher, docs/stability.md; the long sweep's heavy list
    # keeps the old order, so the long sweep's scenes are unchanged.)
    kind = rng.choice(kinds)
    p = {"M": log_uniform(rng, 0.5, 1e8), "alpha": rng.choice([0, 0.05, 1, rng.random()]),
         "gamma_b": log_uniform(rng, 1e-4, 1e4), "phi": rng.choice([1e-6, rng.uniform(0, 0.9)]),
         "T_b": log_uniform(rng, 1e-3, 1e3)}
    p["phi"] = max(p["phi"], 1e-6)
    bath = rng.random() < 0.85
    name = f"fuzz_valid_{index}_{kind}"
    fmt = {k: f"{v:.6g}" for k, v in p.items()}
    if kind == "langevin-stationary":
        return Case(name, "stationary", {**effects("langevin", bath), **physics(**fmt)},
                    exact="langevin", tolerance=1e-6)
    if kind == "kramers-moyal":
        fmt["M"] = f"{log_uniform(rng, 20, 1e8):.6g}"
        return Case(name, "stationary", {**effects("kramers-moyal", bath), **physics(**fmt)})
    if kind == "langevin-evolve":
        T0 = float(fmt["T_b"]) * log_uniform(rng, 0.2, 5)
        return Case(name, "evolve", {**effects("langevin", bath), **physics(**fmt),
                                     **evolve(rng.uniform(0.5, 3), T=f"{T0:.4g}")},
                    exact="langevin-transient")
    if kind == "boltzmann":
        fmt["M"] = f"{log_uniform(rng, 1, 100):.6g}"
        exact = "maxwell-bath" if fmt["alpha"] == "1" and bath else (
            "maxwell-no-bath" if not bath else None)
        return Case(name, "stationary", {**effects("boltzmann", bath), **physics(**fmt)},
                    exact=exact, tolerance=1e-6)
    fmt["M"] = f"{log_uniform(rng, 0.1, 100):.6g}"
    exact = "maxwell-bath" if fmt["alpha"] == "1" and bath else (
        "maxwell-no-bath" if not bath else None)
    # Half the Monte Carlo draws are hard spheres, decided by a stream of the
    # draw's own so that every other draw of a seed stays what it was; their
    # volume fraction is kept below random close packing (0.64).
    if random.Random(f"dimension {index}").random() < 0.5:
        fmt["d"] = "3"
        fmt["phi"] = f"{min(float(fmt['phi']), 0.6):.6g}"
        name += "_3d"
    return Case(name, "monte-carlo", {**effects("langevin", bath), **physics(**fmt),
                                      **monte_carlo(2000, 10)}, exact=exact)


def fuzz_long(rng, index):
    """A long horizon with the error estimate on: End time log-uniform in
    [10, 1e4] relaxation times, Output interval End time / k (k in 1, 2, 4,
    10), every gas model, from a Gaussian start within a factor 3 of T_b.
    M is kept where a scene takes seconds to a minute: langevin over
    [0.5, 1e4], kramers-moyal [20, 1e4], boltzmann [1, 20]."""
    gas = rng.choice(["langevin", "kramers-moyal", "boltzmann"])
    lo, hi = {"langevin": (0.5, 1e4), "kramers-moyal": (20, 1e4), "boltzmann": (1, 20)}[gas]
    p = {"M": log_uniform(rng, lo, hi), "alpha": rng.choice([0, 1, rng.random()]),
         "gamma_b": log_uniform(rng, 1e-2, 1e2), "phi": rng.uniform(1e-3, 0.5),
         "T_b": log_uniform(rng, 1e-2, 1e2)}
    bath = rng.random() < 0.85
    end = log_uniform(rng, 10, 1e4)
    interval = end / rng.choice([1, 2, 4, 10])
    fmt = {k: f"{v:.6g}" for k, v in p.items()}
    T0 = p["T_b"] * log_uniform(rng, 1 / 3, 3)
    exact = "langevin" if gas == "langevin" else (
        "maxwell-bath" if gas == "boltzmann" and fmt["alpha"] == "1" and bath else (
            "maxwell-no-bath" if gas == "boltzmann" and not bath else None))
    return Case(f"fuzz_long_{index}_{gas}", "evolve",
                {**effects(gas, bath), **physics(**fmt),
                 ("Time stepping", "End time"): f"{end:.6g}",
                 ("Time stepping", "Output interval"): f"{interval:.6g}",
                 ("Initial condition", "Temperature"): f"{T0:.4g}",
                 ("Accuracy", "Error estimate"): "on"},
                exact=exact, tolerance=1e-6, estimate=True, timeout=1800)


GARBAGE = ["", "-1", "0", "nan", "inf", "1e400", "abc", "1,2", "0x1p3", "true", "\x00\x01",
           "1e-400", "  ", "∞", "2..3"]
MALFORMED = [g for g in GARBAGE[2:] if g != "0"]


class RawCase(Case):
    """An invalid scene given by its text."""

    def __init__(self, name, text):
        super().__init__(name, "stationary", {}, expect="error", timeout=60)
        self.raw = text

    def text(self):
        return self.raw


def fuzz_invalid(rng, index):
    base = Case("base", rng.choice(["stationary", "evolve", "monte-carlo"]),
                monte_carlo(100, 1)).text().splitlines()
    kind = rng.choice(["out-of-range", "malformed-value", "unknown-entry", "duplicate",
                       "garbage-bytes", "missing-end", "unknown-subsection",
                       "truncated"])
    lines = list(base)
    setters = [i for i, l in enumerate(lines) if l.strip().startswith("set ")]
    i = rng.choice(setters)
    key = lines[i].split("=")[0]
    if kind == "out-of-range":
        ranges = {"Restitution coefficient": ["1.5", "-0.1"], "Packing fraction": ["1", "-1e-3"],
                  "Intruder mass": ["-3", "0", "1e300", "1e-300"], "Bath drag": ["-1"],
                  "Bath temperature": ["-2", "0"], "Walkers": ["-5", "0"]}
        target = rng.choice(list(ranges))
        j = next((k for k in setters if target in lines[k]), None)
        if j is None:
            lines.insert(1, f"subsection Physics\n  set {target} = 1\nend")
            j = 1
            lines[j] = lines[j].replace("= 1", f"= {rng.choice(ranges[target])}")
        else:
            lines[j] = lines[j].split("=")[0] + "= " + rng.choice(ranges[target])
    elif kind == "malformed-value":
        # Never a valid value of any entry ("0" is: alpha = 0, a burn-in of 0;
        # out-of-range values are the kind above).
        lines[i] = key + "= " + rng.choice(MALFORMED)
    elif kind == "unknown-entry":
        lines.insert(i, "  set Intruder colour = blue")
    elif kind == "duplicate":
        lines.insert(i + 1, lines[i])
    elif kind == "garbage-bytes":
        junk = "".join(chr(rng.randrange(1, 256)) for _ in range(rng.randrange(1, 40)))
        # One line, and not a comment: deal.II drops what follows a '#', so
        # junk whose text before its first '#' is blank is a valid line.
        junk = junk.replace("\n", " ")
        if not junk.split("#")[0].strip():
            junk = "x" + junk
        lines.insert(rng.randrange(len(lines)), junk)
    elif kind == "missing-end":
        ends = [k for k, l in enumerate(lines) if l.strip() == "end"]
        del lines[rng.choice(ends)]
    elif kind == "unknown-subsection":
        lines.insert(1, "subsection Physicks\n  set Intruder mass = 5\nend")
    elif kind == "truncated":
        lines = lines[: rng.randrange(2, len(lines))]
        if lines[-1].strip() == "end" or not any(l.startswith("subsection") for l in lines):
            lines.append("subsection Physics")
    return RawCase(f"fuzz_invalid_{index}_{kind}", "\n".join(lines) + "\n")


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    granbath, mode = os.path.abspath(sys.argv[1]), sys.argv[2]
    groups = matrix()
    if mode == "list":
        for name, cases in groups.items():
            print(name + ": " + ", ".join(c.name for c in cases))
        return 0
    if mode == "matrix":
        cases = groups[sys.argv[3]]
        for c in cases:
            if c.known:
                print(f"skip           {c.name} (open: {c.known})")
        counts = run_cases(granbath, [c for c in cases if not c.known])
    elif mode == "fuzz-valid-kinds":
        # The long sweep's valid draws (heavy) of N and SEED, kept to KINDS.
        n, seed, kinds = int(sys.argv[3]), int(sys.argv[4]), sys.argv[5].split(",")
        rng = random.Random(seed)
        drawn = [fuzz_valid(rng, i, heavy=True) for i in range(n)]
        drawn = [c for c in drawn if c.name.split("_", 3)[3] in kinds]
        print(f"valid kinds kept: {', '.join(kinds)} ({len(drawn)} of {n} draws)")
        counts = run_cases(granbath, drawn, quiet=True)
    elif mode == "fuzz-long":
        n, seed = int(sys.argv[3]), int(sys.argv[4])
        rng = random.Random(seed)
        counts = run_cases(granbath, [fuzz_long(rng, k) for k in range(n)])
    elif mode in ("fuzz-valid", "fuzz-invalid"):
        n, seed = int(sys.argv[3]), int(sys.argv[4])
        rng = random.Random(seed)
        make = fuzz_valid if mode == "fuzz-valid" else fuzz_invalid
        counts = run_cases(granbath, [make(rng, k) for k in range(n)])
    elif mode == "long":
        n = int(sys.argv[3]) if len(sys.argv) > 3 else 2000
        kinds = sys.argv[4].split(",") if len(sys.argv) > 4 else None
        total = {"ok": 0, "error": 0, "fail": 0}
        known = [c for cases in groups.values() for c in cases if c.known]
        for name, cases in groups.items():
            for k, v in run_cases(granbath, [c for c in cases if not c.known]).items():
                total[k] += v
        print("open failures (known, docs/stability.md):")
        run_cases(granbath, known)
        heavy_valid = lambda rng, i: fuzz_valid(rng, i, heavy=True)
        n_long = int(os.environ.get("STABILITY_LONG_HORIZONS", "40"))
        print(f"long horizons ({n_long} draws, seed 20261224):")
        rng = random.Random(20261224)
        for k, v in run_cases(granbath, [fuzz_long(rng, i) for i in range(n_long)],
                              quiet=True).items():
            total[k] += v
        for make, seed in ((heavy_valid, 20261215), (fuzz_invalid, 20261216)):
            rng = random.Random(seed)
            drawn = [make(rng, i) for i in range(n)]
            if make is heavy_valid and kinds is not None:
                drawn = [c for c in drawn if c.name.split("_", 3)[3] in kinds]
                print(f"valid kinds kept: {', '.join(kinds)} ({len(drawn)} of {n} draws)")
            for k, v in run_cases(granbath, drawn, quiet=True).items():
                total[k] += v
        print(f"long sweep: {sum(total.values())} scenes tried, {total['ok']} passed, "
              f"{total['error']} clear errors, {total['fail']} anything else")
        counts = total
    else:
        print(__doc__)
        return 2
    return 0 if counts["fail"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
