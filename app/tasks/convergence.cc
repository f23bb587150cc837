// Task = convergence: the scene's model over a ladder of resolutions, its
// error against the exact answer where one is known (else the Richardson
// limit or the finest rung) and the observed order between rungs, with the
// work each rung cost (docs/accuracy.md, "Work-precision task").
//
// The model is the base task's (Convergence/Base task): the FE stationary
// solve or the evolution of the scene's gas model, or the master-equation
// Monte Carlo. The ladder (Convergence/Ladder) refines one resolution entry:
// h = Mesh/Cells per thermal speed, p = Discretization/Element degree,
// tolerance = Time stepping/Relative tolerance (evolve; the absolute
// tolerance scaled with it), walkers = Monte Carlo/Walkers, measured time =
// Monte Carlo/Measurement relaxation times. Every rung is solved in this
// process from the same scene with only that entry changed, and timed from
// the construction of the problem (mesh, assembly) to its last diagnostic.
//
// Exact answers (docs/physics.md): an Ornstein-Uhlenbeck operator (bath,
// langevin) has the Langevin Gaussian as its exact stationary state (T_tr,
// a2 = 0, the mean, D_tr = T_tr/Gamma, and P itself: L1 and L2), and the
// exact Gaussian transient from a Gaussian start. The Monte Carlo samples the
// master equation, whose stationary state is known exactly for the bath alone
// (the Ornstein-Uhlenbeck one), for elastic collisions (alpha = 1, u = 0: the
// Maxwellian at T_b) and for the gas alone (the Maxwellian at
// (1+alpha) M T_g/(2M + (1-alpha) m)).
//
// Files: work_precision.csv and work_precision.json (one row per rung, the
// same columns), work_precision.png (scripts/plot_work_precision.py; a
// warning if it cannot run), summary.json, parameters.prm.

#include <app/monte_carlo_scene.h>
#include <app/output.h>
#include <app/tasks/tasks.h>
#include <kernels/stopwatch.h>
#include <kernels/text.h>
#include <solver/correlation.h>
#include <solver/fokker_planck.h>
#include <solver/time_integrator.h>

#include <deal.II/base/exceptions.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <sys/resource.h>

namespace granbath::tasks
{
  namespace
  {
    using dealii::ExcMessage;
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();

    struct ConvergenceSettings
    {
      std::string         base_task; ///< stationary | evolve | monte-carlo
      std::string         ladder;    ///< h | p | tolerance | walkers | measured time
      std::vector<double> values;    ///< the refined entry's value per rung
      std::string         reference; ///< auto | exact | finest | richardson
      bool                D_tr = true;
    };

    /// The scene entry a ladder refines, for messages and the files.
    std::string
    ladder_entry(const std::string &ladder)
    {
      if (ladder == "h")
        return "Mesh/Cells per thermal speed";
      if (ladder == "p")
        return "Discretization/Element degree";
      if (ladder == "tolerance")
        return "Time stepping/Relative tolerance";
      if (ladder == "walkers")
        return "Monte Carlo/Walkers";
      return "Monte Carlo/Measurement relaxation times";
    }

    /// The measure of resolution x of a rung (orders are d log e / d log x):
    /// cells per thermal speed, degree, 1/tolerance, walkers, measured time.
    double
    resolution(const std::string &ladder, const double value)
    {
      return ladder == "tolerance" ? 1 / value : value;
    }

    /// The scene's own value of the refined entry (the first automatic rung).
    double
    scene_value(const Scene &scene, const std::string &ladder)
    {
      if (ladder == "h")
        return scene.mesh.cells_per_thermal_speed;
      if (ladder == "p")
        return scene.degree;
      if (ladder == "tolerance")
        return scene.time.relative_tolerance;
      const auto mc = monte_carlo_settings(scene);
      return ladder == "walkers" ? static_cast<double>(mc.n_walkers)
                                 : mc.measurement_relaxation_times;
    }

    /// Subsection Convergence, checked against the scene; throws a one-line
    /// message naming the entry and the fix.
    ConvergenceSettings
    read_convergence(const Scene &scene)
    {
      auto &prm = *scene.parameters;
      prm.enter_subsection("Convergence");
      ConvergenceSettings s;
      s.base_task                = prm.get("Base task");
      s.ladder                   = prm.get("Ladder");
      const std::string  values  = trim(prm.get("Values"));
      const unsigned int n_rungs = prm.get_integer("Rungs");
      double             ratio   = prm.get_double("Ratio");
      s.reference                = prm.get("Reference");
      s.D_tr                     = prm.get_bool("Compute D_tr");
      prm.leave_subsection();

      const bool mc = s.base_task == "monte-carlo";
      if (s.ladder == "auto")
        s.ladder = mc ? "walkers" : "h";
      const bool mc_ladder = s.ladder == "walkers" || s.ladder == "measured time";
      AssertThrow(mc == mc_ladder,
                  ExcMessage("Convergence/Ladder = " + s.ladder +
                             " does not refine Convergence/Base task = " + s.base_task +
                             ": use " +
                             (mc ? "walkers or measured time for the Monte Carlo"
                                 : "h, p or tolerance for an FE task") +
                             " (or auto)."));
      AssertThrow(s.ladder != "tolerance" || s.base_task == "evolve",
                  ExcMessage("Convergence/Ladder = tolerance refines the time "
                             "integration, but Convergence/Base task = " +
                             s.base_task +
                             " does none: use h or p, or Base task = evolve."));
      AssertThrow(ratio == 0 || ratio > 1,
                  ExcMessage("Convergence/Ratio = " + std::to_string(ratio) +
                             " must exceed 1 (or be 0: automatic, 2, or 10 for "
                             "tolerance)."));
      const std::string entry = ladder_entry(s.ladder);
      if (values.empty())
      {
        // From the scene's own value, refined by Ratio (p: one degree a rung).
        if (ratio == 0)
          ratio = s.ladder == "tolerance" ? 10 : 2;
        const double start = scene_value(scene, s.ladder);
        for (unsigned int k = 0; k < n_rungs; ++k)
          s.values.push_back(s.ladder == "p"           ? start + k
                             : s.ladder == "tolerance" ? start / std::pow(ratio, k)
                             : s.ladder == "walkers"
                                 ? std::round(start * std::pow(ratio, k))
                                 : start * std::pow(ratio, k));
      }
      else
      {
        std::istringstream in(values);
        for (std::string item; std::getline(in, item, ',');)
        {
          const std::string t   = trim(item);
          char             *end = nullptr;
          const double      x   = std::strtod(t.c_str(), &end);
          AssertThrow(!t.empty() && end == t.c_str() + t.size() && std::isfinite(x) &&
                          x > 0,
                      ExcMessage("Convergence/Values = '" + values + "': '" + t +
                                 "' is not a positive number; write the values of " +
                                 entry + " as a comma list, e.g. '1, 2, 4'."));
          s.values.push_back(x);
        }
        AssertThrow(values.back() != ',',
                    ExcMessage("Convergence/Values = '" + values +
                               "' ends with a comma; write a comma list, e.g. "
                               "'1, 2, 4'."));
      }
      AssertThrow(s.values.size() >= 2 && s.values.size() <= 12,
                  ExcMessage("Convergence/Values: " + std::to_string(s.values.size()) +
                             " rung(s); a ladder needs 2 to 12 values of " + entry +
                             "."));
      for (std::size_t k = 0; k < s.values.size(); ++k)
      {
        const double       x = s.values[k];
        std::ostringstream bad;
        bad << std::setprecision(6) << "Convergence/Values: " << entry << " = " << x;
        if (s.ladder == "p")
          AssertThrow(x == std::floor(x) && x >= 1 && x <= 6,
                      ExcMessage(bad.str() + " is no element degree; use whole "
                                             "numbers 1 to 6."));
        if (s.ladder == "h")
          AssertThrow(x >= 0.01,
                      ExcMessage(bad.str() + " is below the entry's minimum 0.01."));
        if (s.ladder == "tolerance")
          AssertThrow(x >= 100 * std::numeric_limits<double>::epsilon() && x < 1,
                      ExcMessage(bad.str() + " lies outside what ARKODE accepts; "
                                             "use tolerances in [1e-13, 1)."));
        if (s.ladder == "walkers")
          AssertThrow(x == std::floor(x) && x >= monte_carlo_settings(scene).n_batches,
                      ExcMessage(bad.str() +
                                 ": walkers must be whole numbers of at least "
                                 "Monte Carlo/Batches (every batch needs one)."));
        if (k > 0)
          AssertThrow(
              resolution(s.ladder, x) > resolution(s.ladder, s.values[k - 1]),
              ExcMessage("Convergence/Values: the rungs must refine " + entry +
                         " step by step (" +
                         (s.ladder == "tolerance" ? "decreasing" : "increasing") +
                         "), coarsest first."));
      }
      return s;
    }

    /// Reset the peak resident set size of this process (Linux clear_refs 5);
    /// false if the kernel does not allow it.
    bool
    reset_peak_memory()
    {
      std::ofstream f("/proc/self/clear_refs");
      f << "5";
      f.flush();
      return f.good();
    }

    /// Peak resident set size in MB since the last reset (VmHWM), else the
    /// process's peak (getrusage).
    double
    peak_memory_mb()
    {
      std::ifstream status("/proc/self/status");
      for (std::string line; std::getline(status, line);)
        if (line.rfind("VmHWM:", 0) == 0)
          return std::stod(line.substr(6)) / 1024;
      rusage usage{};
      getrusage(RUSAGE_SELF, &usage);
      return usage.ru_maxrss / 1024.0;
    }

    /// One quantity of one rung: the value, the Monte Carlo's standard error
    /// (NaN for FE), the exact value if known (else NaN).
    struct Measured
    {
      double value          = nan;
      double standard_error = nan;
      double exact          = nan;
    };

    struct Rung
    {
      double                          value = 0; ///< of the refined entry
      std::map<std::string, double>   work;      ///< dofs, steps, walkers, ...
      double                          wall_time_s = 0;
      double                          peak_memory = 0;
      std::map<std::string, Measured> quantities;
      std::string                     solver; ///< of the FE solves
    };

    /// Quantities in the order of the files.
    const std::vector<std::string> quantity_order = {
        "T_tr", "a2", "D_tr", "mean_vx", "mean_vy", "mean_vz", "L1_P", "L2_P"};

    /// The mean velocity's components, as the files name them (d of them).
    const std::array<const char *, 3> mean_names = {{"mean_vx", "mean_vy", "mean_vz"}};

    /// The exact Ornstein-Uhlenbeck transient from the Gaussian start
    /// (docs/physics.md): the mean relaxes at Gamma/M, the temperature at
    /// 2 Gamma/M, a2 = 0; physical time \p t.
    void
    set_exact_transient(const Scene &scene, const double t, Rung &rung)
    {
      const auto   th    = scene.reference_theory();
      const double decay = std::exp(-th.Gamma * t / th.intruder_mass);
      rung.quantities["T_tr"].exact =
          th.T_tr + (scene.initial.temperature - th.T_tr) * decay * decay;
      rung.quantities["a2"].exact = 0;
      for (unsigned int i = 0; i < scene.physics.dimension; ++i)
        rung.quantities[mean_names[i]].exact =
            th.mean_velocity[i] + (scene.initial.mean[i] - th.mean_velocity[i]) * decay;
    }

    template <int dim>
    Rung
    solve_fe_rung(const Scene &scene, const ConvergenceSettings &c, const double x)
    {
      Scene s = scene;
      if (c.ladder == "h")
        s.mesh.cells_per_thermal_speed = x;
      else if (c.ladder == "p")
        s.degree = static_cast<unsigned int>(x);
      else
      {
        s.time.absolute_tolerance *= x / s.time.relative_tolerance;
        s.time.relative_tolerance = x;
      }
      s.starts_from_initial_condition = c.base_task == "evolve";
      Rung rung;
      rung.value = x;
      reset_peak_memory();
      const Stopwatch                stopwatch;
      const FokkerPlanckProblem<dim> problem(s);
      Diagnostics                    d{};
      if (c.base_task == "stationary")
      {
        const auto h = problem.stationary_solution();
        d            = problem.diagnostics(h, 0.0);
        if (c.D_tr)
          rung.quantities["D_tr"].value =
              fe_velocity_autocorrelation(problem, h, {}, s.time).D_tr;
        rung.work["steps"] = 0;
      }
      else
      {
        auto h     = problem.initial_condition();
        auto stats = integrate_linear_system(
            problem.mass_matrix(),
            problem.discrete_operator(),
            problem.time_settings(s.time),
            problem.dof_weights(),
            0.0,
            {s.time.end_time},
            h,
            [&](const double, const dealii::Vector<double> &y, const auto &)
            { d = problem.diagnostics(y, s.time.end_time); });
        rung.work["steps"] = stats.n_steps;
      }
      rung.wall_time_s                     = stopwatch.seconds();
      rung.peak_memory                     = peak_memory_mb();
      rung.work["n_dofs"]                  = problem.n_dofs();
      rung.work["n_cells"]                 = problem.n_cells();
      rung.work["degree"]                  = s.degree;
      rung.work["cells_per_thermal_speed"] = s.mesh.cells_per_thermal_speed;
      rung.work["relative_tolerance"]      = s.time.relative_tolerance;
      // The solver OperatorSolver picks (docs/architecture.md).
      const bool nonlocal = problem.discrete_operator().near_field() != nullptr;
      if (c.base_task == "stationary")
        rung.solver = nonlocal ? "near-field factorisation (UMFPACK) + GMRES"
                               : "direct (UMFPACK + Woodbury)";
      else
      {
        const auto time = problem.time_settings(s.time);
        rung.solver     = "ARKODE " +
                      choice_word(time.method, TimeSteppingSettings::method_words) +
                      ", " +
                      choice_word(time.preconditioner,
                                  TimeSteppingSettings::preconditioner_words) +
                      " preconditioner";
      }
      rung.quantities["T_tr"].value = d.T_tr;
      rung.quantities["a2"].value   = d.a2;
      for (unsigned int i = 0; i < dim; ++i)
        rung.quantities[mean_names[i]].value = d.mean_velocity[i];

      // Exact answers of an Ornstein-Uhlenbeck operator.
      const auto th = scene.reference_theory();
      if (c.base_task == "stationary" && problem.properties().ornstein_uhlenbeck)
      {
        rung.quantities["T_tr"].exact = th.T_tr;
        rung.quantities["a2"].exact   = 0;
        for (unsigned int i = 0; i < dim; ++i)
          rung.quantities[mean_names[i]].exact = th.mean_velocity[i];
        if (c.D_tr)
          rung.quantities["D_tr"].exact = th.D_tr;
        rung.quantities["L1_P"] = {d.L1_stationary, nan, 0.0};
        rung.quantities["L2_P"] = {d.L2_stationary, nan, 0.0};
      }
      if (c.base_task == "evolve" && problem.has_exact_transient())
      {
        set_exact_transient(s, d.t, rung);
        rung.quantities["L1_P"] = {d.L1_exact, nan, 0.0};
        rung.quantities["L2_P"] = {d.L2_exact, nan, 0.0};
      }
      return rung;
    }

    Rung
    solve_fe_rung(const Scene &scene, const ConvergenceSettings &c, const double x)
    {
      return scene.physics.dimension == 3 ? solve_fe_rung<3>(scene, c, x)
                                          : solve_fe_rung<2>(scene, c, x);
    }

    Rung
    solve_monte_carlo_rung(const Scene               &scene,
                           const ConvergenceSettings &c,
                           const double               x,
                           const bool                 progress)
    {
      monte_carlo::Settings settings = monte_carlo_settings(scene);
      settings.progress              = progress;
      if (c.ladder == "walkers")
        settings.n_walkers = static_cast<std::uint64_t>(x);
      else
      {
        settings.measurement_relaxation_times = x;
        settings.measurement_time             = 0;
      }
      Rung rung;
      rung.value = x;
      reset_peak_memory();
      const Stopwatch           stopwatch;
      const monte_carlo::Result r            = run_scene_monte_carlo(scene, settings);
      rung.wall_time_s                       = stopwatch.seconds();
      rung.peak_memory                       = peak_memory_mb();
      rung.work["n_walkers"]                 = static_cast<double>(r.n_walkers);
      rung.work["measured_relaxation_times"] = r.measurement_time / r.time_unit;
      rung.work["collisions"]                = static_cast<double>(r.collisions);
      const auto set = [&](const char *name, const monte_carlo::Estimate &e) {
        rung.quantities[name] = {e.value, e.error, nan};
      };
      set("T_tr", r.T_tr);
      set("a2", r.a2);
      set("D_tr", r.D_tr);
      for (unsigned int i = 0; i < scene.physics.dimension; ++i)
        set(mean_names[i], r.mean_velocity[i]);

      // The master equation's exact stationary states (docs/physics.md).
      const auto           &p   = scene.physics;
      const bool            gas = scene.gas_model != "none";
      const bool            u0  = std::all_of(p.gas_mean_velocity.begin(),
                                  p.gas_mean_velocity.end(),
                                  [](const double u) { return u == 0; });
      const double          T_g = scene.gas_state().T_g;
      std::optional<double> T_exact;
      if (!gas)
        T_exact = p.bath_temperature;
      else if (!scene.bath)
        T_exact = (1 + p.restitution) * p.intruder_mass * T_g /
                  (2 * p.intruder_mass + (1 - p.restitution) * p.gas_mass);
      else if (p.restitution == 1 && u0)
        T_exact = p.bath_temperature;
      if (T_exact)
      {
        rung.quantities["T_tr"].exact = *T_exact;
        rung.quantities["a2"].exact   = 0;
        for (unsigned int i = 0; i < scene.physics.dimension; ++i)
          rung.quantities[mean_names[i]].exact =
              scene.bath ? 0.0 : p.gas_mean_velocity[i];
        if (!gas)
          rung.quantities["D_tr"].exact = scene.reference_theory().D_tr;
      }
      return rung;
    }

    /// What a quantity's errors are measured against.
    struct Reference
    {
      std::string kind; ///< exact | richardson | finest | none
      double      value = nan;
      double      order = nan; ///< richardson: the order it assumed
    };

    /// The reference of quantity \p q over \p rungs (Convergence/Reference):
    /// exact if known (unless finest or richardson is asked for), else the
    /// Richardson limit where the last three rungs allow one, else the finest
    /// rung; the kind returned says which.
    Reference
    reference_of(const std::string         &q,
                 const std::vector<Rung>   &rungs,
                 const ConvergenceSettings &c)
    {
      const auto &last  = rungs.back().quantities.at(q);
      const bool  exact = std::isfinite(last.exact);
      if (exact && c.reference != "finest" && c.reference != "richardson")
        return {"exact", last.exact, nan};
      AssertThrow(c.reference != "exact",
                  ExcMessage("Convergence/Reference = exact, but no exact answer is "
                             "known for " +
                             q +
                             " of this scene (docs/accuracy.md lists them); use "
                             "auto, finest or richardson."));
      const bool        statistical = std::isfinite(last.standard_error);
      const std::size_t n           = rungs.size();
      // Richardson on the last three rungs of a geometric ladder: the order
      // from the ratio of successive changes, the limit one step beyond.
      if (c.reference != "finest" && !statistical && n >= 3)
      {
        const double x0 = resolution(c.ladder, rungs[n - 3].value),
                     x1 = resolution(c.ladder, rungs[n - 2].value),
                     x2 = resolution(c.ladder, rungs[n - 1].value);
        const double r  = x2 / x1;
        const double q0 = rungs[n - 3].quantities.at(q).value,
                     q1 = rungs[n - 2].quantities.at(q).value,
                     q2 = rungs[n - 1].quantities.at(q).value;
        const double d1 = q1 - q0, d2 = q2 - q1;
        const bool   geometric = c.ladder != "p" && std::abs(x1 / x0 / r - 1) < 1e-9;
        if (geometric && d1 != 0 && d2 != 0 && d1 * d2 > 0 &&
            std::abs(d2) < std::abs(d1))
        {
          const double order = std::log(d1 / d2) / std::log(r);
          return {"richardson", q2 + d2 / (std::pow(r, order) - 1), order};
        }
      }
      return {"finest", last.value, nan};
    }

    std::string
    csv_field(const nlohmann::json &v)
    {
      if (v.is_null())
        return "";
      return v.is_string() ? v.get<std::string>() : v.dump();
    }

    /// The ladder's rungs solved in order, each reported as it finishes.
    std::vector<Rung>
    solve_rungs(const Scene               &scene,
                const ConvergenceSettings &c,
                const RunRecord           &record)
    {
      const bool         mc    = c.base_task == "monte-carlo";
      const std::string  entry = ladder_entry(c.ladder);
      std::ostringstream over;
      over << std::setprecision(6);
      for (std::size_t k = 0; k < c.values.size(); ++k)
        over << (k ? ", " : "") << c.values[k];
      record.banner(
          ": Task = " + c.base_task + " at " + entry + " = " + over.str() +
          (mc ? " (master-equation Monte Carlo)" : ", gas model " + scene.gas_model));

      std::vector<Rung> rungs;
      for (std::size_t k = 0; k < c.values.size(); ++k)
      {
        rungs.push_back(
            mc ? solve_monte_carlo_rung(scene, c, c.values[k], record.progress())
               : solve_fe_rung(scene, c, c.values[k]));
        if (!c.D_tr || c.base_task == "evolve")
          rungs.back().quantities.erase("D_tr");
        if (record.talk())
        {
          const auto &r = rungs.back();
          std::cout << std::setprecision(10) << "  rung " << k + 1 << "/"
                    << c.values.size() << ": " << entry << " = " << c.values[k]
                    << ", T_tr = " << r.quantities.at("T_tr").value
                    << ", a2 = " << r.quantities.at("a2").value << ", "
                    << std::setprecision(3) << r.wall_time_s << " s, " << r.peak_memory
                    << " MB\n"
                    << std::flush;
        }
      }
      return rungs;
    }

    /// The ladder as a table: the quantities present at every rung, their
    /// references, the columns and one row per rung of work_precision.csv.
    struct Table
    {
      std::vector<std::string>         quantities;
      std::map<std::string, Reference> references;
      nlohmann::json                   reference_json;
      std::vector<std::string>         columns;
      nlohmann::json                   rows = nlohmann::json::array();
    };

    /// Row \p k of the table: the rung's work, and per quantity its value,
    /// error against the reference and observed order from the rung before.
    nlohmann::json
    rung_row(const std::vector<Rung>   &rungs,
             const std::size_t          k,
             const Table               &t,
             const ConvergenceSettings &c)
    {
      const bool     mc = c.base_task == "monte-carlo";
      const Rung    &r  = rungs[k];
      nlohmann::json j;
      j["rung"]           = k;
      j["value"]          = r.value;
      j["resolution"]     = resolution(c.ladder, r.value);
      j["wall_time_s"]    = r.wall_time_s;
      j["peak_memory_mb"] = r.peak_memory;
      for (const auto &w : r.work)
        j[w.first] = w.second;
      for (const auto &q : t.quantities)
      {
        const auto  &m    = r.quantities.at(q);
        const auto  &ref  = t.references.at(q);
        const bool   self = ref.kind == "finest" && k + 1 == rungs.size();
        const double e    = self ? nan : std::abs(m.value - ref.value);
        j[q]              = number_or_null(m.value);
        if (mc)
          j[q + "_stderr"] = number_or_null(m.standard_error);
        j[q + "_error"] = number_or_null(e);
        // d log e / d log x from the rung before.
        double order = nan, stderr_order = nan;
        if (k > 0)
        {
          const auto  &before = rungs[k - 1].quantities.at(q);
          const double e0     = std::abs(before.value - ref.value);
          const double lx     = std::log(resolution(c.ladder, r.value) /
                                     resolution(c.ladder, rungs[k - 1].value));
          if (e > 0 && e0 > 0)
            order = -std::log(e / e0) / lx;
          if (mc && m.standard_error > 0 && before.standard_error > 0)
            stderr_order = -std::log(m.standard_error / before.standard_error) / lx;
        }
        j[q + "_order"] = number_or_null(order);
        if (mc)
          j[q + "_stderr_order"] = number_or_null(stderr_order);
      }
      return j;
    }

    Table
    tabulate(const std::vector<Rung> &rungs, const ConvergenceSettings &c)
    {
      const bool mc = c.base_task == "monte-carlo";
      Table      t;
      for (const auto &q : quantity_order)
        if (std::all_of(rungs.begin(),
                        rungs.end(),
                        [&](const Rung &r) { return r.quantities.count(q) > 0; }))
          t.quantities.push_back(q);
      for (const auto &q : t.quantities)
        t.references[q] = reference_of(q, rungs, c);

      t.columns = {"rung", "value", "resolution", "wall_time_s", "peak_memory_mb"};
      for (const auto &w : rungs.front().work)
        t.columns.push_back(w.first);
      for (const auto &q : t.quantities)
      {
        t.columns.push_back(q);
        if (mc)
          t.columns.push_back(q + "_stderr");
        t.columns.push_back(q + "_error");
        t.columns.push_back(q + "_order");
        if (mc)
          t.columns.push_back(q + "_stderr_order");
      }
      for (std::size_t k = 0; k < rungs.size(); ++k)
        t.rows.push_back(rung_row(rungs, k, t, c));

      for (const auto &q : t.quantities)
        t.reference_json[q] = {{"kind", t.references[q].kind},
                               {"value", number_or_null(t.references[q].value)},
                               {"order", number_or_null(t.references[q].order)}};
      return t;
    }

    /// work_precision.csv, work_precision.json and the plot drawn from it.
    void
    write_work_precision(RunRecord                 &record,
                         const Scene               &scene,
                         const ConvergenceSettings &c,
                         const std::string         &solver,
                         const Table               &t)
    {
      const std::string entry = ladder_entry(c.ladder);
      nlohmann::json    table = {
             {"scene", scene.file},
             {"base_task", c.base_task},
             {"gas_model", scene.gas_model},
             {"solver", solver},
             {"ladder", c.ladder},
             {"entry", entry},
             {"resolution", c.ladder == "tolerance" ? "1/tolerance" : entry},
             {"quantities", t.quantities},
             {"reference", t.reference_json},
             {"columns", t.columns},
             {"rungs", t.rows}};
      std::ostringstream csv;
      for (std::size_t i = 0; i < t.columns.size(); ++i)
        csv << (i ? "," : "") << t.columns[i];
      csv << '\n' << std::setprecision(17);
      for (const auto &row : t.rows)
      {
        for (std::size_t i = 0; i < t.columns.size(); ++i)
          csv << (i ? "," : "") << csv_field(row[t.columns[i]]);
        csv << '\n';
      }
      record.write_now("work_precision.csv", csv.str());
      record.write_now("work_precision.json", table.dump(2) + "\n");
      record.plot(
          "plot_work_precision.py", {"work_precision.json"}, "work_precision.png");
    }

    /// summary.json's convergence block: the ladder and, per quantity,
    /// values, errors and orders as lists.
    nlohmann::json
    convergence_summary(const ConvergenceSettings &c,
                        const std::string         &solver,
                        const std::vector<Rung>   &rungs,
                        const Table               &t)
    {
      const bool     mc = c.base_task == "monte-carlo";
      nlohmann::json per_quantity;
      for (const auto &q : t.quantities)
      {
        nlohmann::json values = nlohmann::json::array(), errors = values,
                       orders = values;
        for (const auto &row : t.rows)
        {
          values.push_back(row[q]);
          errors.push_back(row[q + "_error"]);
          orders.push_back(row[q + "_order"]);
        }
        per_quantity[q] = {{"values", values},
                           {"errors", errors},
                           {"orders", orders},
                           {"reference", t.reference_json[q]}};
        if (mc)
        {
          nlohmann::json stderrs = nlohmann::json::array(), so = stderrs;
          for (const auto &row : t.rows)
          {
            stderrs.push_back(row[q + "_stderr"]);
            so.push_back(row[q + "_stderr_order"]);
          }
          per_quantity[q]["stderrs"]       = stderrs;
          per_quantity[q]["stderr_orders"] = so;
        }
      }
      nlohmann::json times = nlohmann::json::array();
      for (const auto &r : rungs)
        times.push_back(r.wall_time_s);
      return {{"base_task", c.base_task},
              {"solver", solver},
              {"ladder", c.ladder},
              {"entry", ladder_entry(c.ladder)},
              {"values", c.values},
              {"wall_time_s", times},
              {"quantities", per_quantity}};
    }

    /// The errors per quantity on stdout, coarsest rung first.
    void
    print_errors(const RunRecord &record, const std::size_t n_rungs, const Table &t)
    {
      std::cout << "  quantity   reference            error (coarsest -> finest)\n";
      for (const auto &q : t.quantities)
      {
        std::cout << "  " << std::left << std::setw(10) << q << " " << std::setw(10)
                  << t.references.at(q).kind << std::right << std::setprecision(10)
                  << std::setw(11) << t.references.at(q).value << " ";
        for (const auto &row : t.rows)
          std::cout << " " << std::setprecision(2) << csv_field(row[q + "_error"]);
        std::cout << "\n";
      }
      std::cout << "granbath: " << n_rungs << " rungs, " << std::setprecision(3)
                << record.elapsed_seconds() << " s; results in "
                << record.place("work_precision.csv") << "\n";
    }

    nlohmann::json
    run(const Scene &scene, const RunOptions &options)
    {
      const ConvergenceSettings c = read_convergence(scene);
      RunRecord                 record(scene, options);
      const std::vector<Rung>   rungs = solve_rungs(scene, c, record);
      const Table               table = tabulate(rungs, c);
      const std::string         solver =
          c.base_task == "monte-carlo" ? "Monte Carlo" : rungs.back().solver;
      write_work_precision(record, scene, c, solver, table);
      record.summary()["convergence"] = convergence_summary(c, solver, rungs, table);
      const auto summary              = record.finish();
      if (record.talk())
        print_errors(record, rungs.size(), table);
      return summary;
    }
  } // namespace

  TaskEntry
  convergence()
  {
    TaskEntry t;
    t.name        = "convergence";
    t.description = "runs Convergence/Base task over a ladder of resolutions (h, p, "
                    "time tolerance; walkers or measured time for the Monte Carlo) "
                    "and writes work_precision.csv/.json/.png: work, error against "
                    "the exact answer or the extrapolated limit, observed order "
                    "(subsection Convergence; docs/accuracy.md)";
    t.subsection  = "Convergence";
    t.declare_parameters = [](dealii::ParameterHandler &prm)
    {
      using namespace dealii;
      prm.enter_subsection("Convergence");
      prm.declare_entry("Base task",
                        "stationary",
                        Patterns::Selection("stationary|evolve|monte-carlo"),
                        "The model run at every rung: the FE stationary solve or "
                        "evolution of the scene's gas model, or the master-equation "
                        "Monte Carlo.");
      prm.declare_entry(
          "Ladder",
          "auto",
          Patterns::Selection("auto|h|p|tolerance|walkers|measured time"),
          "The refined entry: h = Mesh/Cells per thermal speed, p = "
          "Discretization/Element degree, tolerance = Time stepping/Relative "
          "tolerance (evolve; Absolute tolerance scaled with it), walkers = Monte "
          "Carlo/Walkers, measured time = Monte Carlo/Measurement relaxation "
          "times. auto: h for FE, walkers for the Monte Carlo.");
      prm.declare_entry("Values",
                        "",
                        Patterns::Anything(),
                        "The refined entry's value at each rung, coarsest first, as "
                        "a comma list; empty = Rungs values from the scene's own, "
                        "refined by Ratio (p: one degree a rung).");
      prm.declare_entry("Rungs",
                        "4",
                        Patterns::Integer(2, 12),
                        "Number of rungs of the automatic ladder.");
      prm.declare_entry("Ratio",
                        "0",
                        Patterns::Double(0),
                        "Refinement ratio between rungs of the automatic ladder "
                        "(> 1; tolerance: divides); 0 = 2 (10 for tolerance).");
      prm.declare_entry("Reference",
                        "auto",
                        Patterns::Selection("auto|exact|finest|richardson"),
                        "What errors are measured against: the exact answer where "
                        "one is known (auto), else the Richardson limit of the last "
                        "three rungs of a geometric FE ladder, else the finest rung; "
                        "finest and richardson skip the exact answer.");
      prm.declare_entry("Compute D_tr",
                        "true",
                        Patterns::Bool(),
                        "Base task = stationary: D_tr = int C dt from the FE "
                        "operator (fe_velocity_autocorrelation) at every rung, "
                        "timed with it.");
      prm.leave_subsection();
    };
    t.validate = [](Scene &s)
    {
      const ConvergenceSettings c     = read_convergence(s);
      const TaskEntry          &base  = find_task(c.base_task);
      s.starts_from_initial_condition = base.starts_from_initial_condition;
      if (s.starts_from_initial_condition &&
          s.initial.type == InitialConditionSettings::Type::function)
      {
        if (s.physics.dimension == 2)
          parse_initial_function<2>(s.initial);
        else
          parse_initial_function<3>(s.initial);
      }
      base.validate(s);
    };
    t.dimensions = {2, 3};
    t.run        = run;
    return t;
  }
} // namespace granbath::tasks
