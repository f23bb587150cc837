// Task = evolve and Task = stationary: the FE problem of the scene's active
// effects, evolved in time from the initial condition (ARKODE) or solved for
// its stationary state directly; summary.json, timeseries.csv, optional VTU
// snapshots.

#include <app/output.h>
#include <app/tasks/tasks.h>
#include <fe/adaptive_evolution.h>
#include <fe/fokker_planck.h>
#include <fe/time_integrator.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <unistd.h>
#include <utility>

namespace granbath::tasks
{
  namespace
  {
    std::string
    csv_header()
    {
      return "t,t_relaxation,mass,mean_vx,mean_vy,T_tr,a2,min_P,negative_mass,"
             "L1_stationary,L2_stationary,L1_exact,L2_exact,L2_exact_relative,max_P\n";
    }

    /// A CSV field: empty for an absent value (NaN: no exact solution), so
    /// that no output holds a NaN (docs/stability.md).
    std::string
    field(const double x)
    {
      if (std::isnan(x))
        return "";
      std::ostringstream s;
      s << std::setprecision(16) << x;
      return s.str();
    }

    std::string
    csv_row(const Diagnostics &d, const double t_scaled)
    {
      std::ostringstream s;
      s << std::setprecision(16) << d.t << ',' << t_scaled << ',' << d.mass << ','
        << d.mean_velocity[0] << ',' << d.mean_velocity[1] << ',' << d.T_tr << ','
        << d.a2 << ',' << d.min_P << ',' << d.negative_mass << ',' << d.L1_stationary
        << ',' << d.L2_stationary << ',' << field(d.L1_exact) << ','
        << field(d.L2_exact) << ',' << field(d.L2_exact_relative) << ',' << d.max_P
        << '\n';
      return s.str();
    }

    /// Rate-limited progress line on stderr.
    class Progress
    {
    public:
      Progress(const bool enabled_, const double t_end_)
          : enabled(enabled_), t_end(t_end_), tty(isatty(STDERR_FILENO))
      {
      }
      void
      update(const double t, const long steps)
      {
        const double elapsed = stopwatch.seconds();
        if (!enabled || elapsed - last < 1.0)
          return;
        last              = elapsed;
        const double frac = t / t_end;
        const double left = frac > 0 ? elapsed * (1 - frac) / frac : 0;
        std::cerr << (tty ? "\r" : "") << "granbath: t = " << std::setprecision(3) << t
                  << " of " << t_end << " relaxation times (" << std::setprecision(3)
                  << 100 * frac << "%), " << steps << " steps, " << elapsed
                  << " s elapsed, ~" << left << " s left" << (tty ? "   " : "\n")
                  << std::flush;
        printed = true;
      }
      ~Progress()
      {
        if (printed && tty)
          std::cerr << '\n';
      }

    private:
      bool      enabled;
      double    t_end;
      bool      tty;
      Stopwatch stopwatch;
      double    last    = 0;
      bool      printed = false;
    };

    /// What the run computed, for the summary.
    struct Outcome
    {
      Diagnostics               last{};
      TimeIntegrationStatistics stats;
      double                    max_mass_drift = 0;
      double                    solve_seconds  = 0;
      std::string               timeseries     = csv_header();
      std::vector<std::string>  snapshots;
    };

    void
    announce(const RunRecord           &record,
             const Scene               &scene,
             const FokkerPlanckProblem &problem)
    {
      record.banner();
      if (!record.talk())
        return;
      const auto gas = scene.gas_state();
      for (const auto &s : problem.effect_summaries())
        std::cout << "  effect " << s << "\n";
      std::cout << "  gas: n = " << gas.n << ", g2 = " << gas.g2
                << ", chi = " << gas.chi << ", T_g = " << gas.T_g << "\n"
                << "  mesh: " << problem.n_cells() << " cells, Q" << scene.degree
                << ", " << problem.n_dofs()
                << " dofs, |v| <= " << problem.domain_half_width()
                << " thermal speeds, unknown "
                << (problem.unknown_kind() == Unknown::density ? "density"
                                                               : "gaussian-ratio")
                << ", " << problem.n_matrix_entries() << " matrix entries, assembly "
                << problem.assembly_time_s() << " s\n";
    }

    /// VTU snapshot \p index of \p state, when the scene asks for snapshots.
    void
    snapshot(const RunRecord              &record,
             const Scene                  &scene,
             const FokkerPlanckProblem    &problem,
             const dealii::Vector<double> &state,
             Outcome                      &outcome)
    {
      if (!scene.output.snapshots)
        return;
      std::ostringstream name;
      name << "P-" << std::setw(4) << std::setfill('0') << outcome.snapshots.size()
           << ".vtu";
      const std::string path = record.path(name.str());
      problem.write_vtu(state, path + ".tmp");
      std::filesystem::rename(path + ".tmp", path);
      outcome.snapshots.push_back(name.str());
    }

    Outcome
    solve_stationary(const RunRecord           &record,
                     const Scene               &scene,
                     const FokkerPlanckProblem &problem)
    {
      Outcome         outcome;
      const Stopwatch stopwatch;
      const auto      h     = problem.stationary_solution();
      outcome.solve_seconds = stopwatch.seconds();
      outcome.last          = problem.diagnostics(h, 0.0);
      outcome.last.t        = std::numeric_limits<double>::infinity();
      outcome.timeseries +=
          csv_row(outcome.last, std::numeric_limits<double>::infinity());
      snapshot(record, scene, problem, h, outcome);
      return outcome;
    }

    /// The output times, in relaxation times: every Output interval, and the end.
    std::vector<double>
    output_times(const TimeSteppingSettings &time)
    {
      const double t_end    = time.end_time;
      const double interval = time.output_interval > 0 ? time.output_interval : t_end;
      std::vector<double> times;
      for (unsigned int k = 1; k * interval < t_end * (1 - 1e-12); ++k)
        times.push_back(k * interval);
      if (t_end > 0)
        times.push_back(t_end);
      return times;
    }

    Outcome
    evolve_in_time(const RunRecord           &record,
                   const Scene               &scene,
                   const FokkerPlanckProblem &problem)
    {
      Outcome      outcome;
      auto         h = problem.initial_condition();
      Progress     progress(record.progress(), scene.time.end_time);
      double       initial_mass = 0;
      unsigned int index        = 0;
      outcome.stats             = integrate_linear_system(
          problem.mass_matrix(),
          problem.discrete_operator(),
          problem.time_settings(scene.time),
          problem.dof_weights(),
          0.0,
          output_times(scene.time),
          h,
          [&](const double                     t,
              const dealii::Vector<double>    &y,
              const TimeIntegrationStatistics &s)
          {
            outcome.last = problem.diagnostics(y, t);
            if (index++ == 0)
              initial_mass = outcome.last.mass;
            outcome.max_mass_drift =
                std::max(outcome.max_mass_drift,
                         std::abs(outcome.last.mass - initial_mass) / initial_mass);
            outcome.timeseries += csv_row(outcome.last, t);
            snapshot(record, scene, problem, y, outcome);
            progress.update(t, s.n_steps);
          });
      return outcome;
    }

    /// Evolution on stage meshes that follow the distribution
    /// (fe/adaptive_evolution.h); \p problem becomes the last stage's.
    Outcome
    evolve_in_stages(const RunRecord                      &record,
                     const Scene                          &scene,
                     const FeSettings                     &fe_scene,
                     std::unique_ptr<FokkerPlanckProblem> &problem,
                     nlohmann::json                       &stages)
    {
      Outcome  outcome;
      Progress progress(record.progress(), scene.time.end_time);
      double   initial_mass = 0, max_exact = 0, min_ratio = 1, initial_ratio = 1;
      bool     first  = true;
      auto     result = evolve_adaptively(
          fe_scene,
          AdaptiveEvolutionSettings{},
          output_times(scene.time),
          [&](const FokkerPlanckProblem       &stage,
              const double                     t,
              const dealii::Vector<double>    &y,
              const TimeIntegrationStatistics &s)
          {
            outcome.last = stage.diagnostics(y, t);
            if (std::exchange(first, false))
              initial_mass = outcome.last.mass;
            outcome.max_mass_drift =
                std::max(outcome.max_mass_drift,
                         std::abs(outcome.last.mass - initial_mass) / initial_mass);
            outcome.timeseries += csv_row(outcome.last, t);
            if (!std::isnan(outcome.last.L2_exact_relative))
              max_exact = std::max(max_exact, outcome.last.L2_exact_relative);
            // t = 0 is the projection of the initial condition, the same on
            // a static mesh; t > 0 is what the evolution did.
            (t == 0 ? initial_ratio : min_ratio) =
                std::min(t == 0 ? initial_ratio : min_ratio,
                         outcome.last.min_P / outcome.last.max_P);
            snapshot(record, scene, stage, y, outcome);
            progress.update(t, s.n_steps);
          });
      outcome.stats             = result.stats;
      problem                   = std::move(result.problem);
      double max_transfer_error = 0, max_mass_defect = 0;
      stages = nlohmann::json::array();
      for (const auto &st : result.stages)
      {
        max_transfer_error = std::max(max_transfer_error, st.transfer_error);
        max_mass_defect = std::max(max_mass_defect, std::abs(st.transfer_mass_defect));
        stages.push_back({{"t_start", st.t_start},
                          {"t_end", st.t_end},
                          {"n_dofs", st.n_dofs},
                          {"n_cells", st.n_cells},
                          {"start_mean", {st.start[0], st.start[1]}},
                          {"start_width", st.start[2]},
                          {"transfer_error", st.transfer_error},
                          {"transfer_mass_defect", st.transfer_mass_defect},
                          {"assembly_time_s", st.assembly_time_s},
                          {"steps", st.n_steps}});
      }
      stages = {{"count", result.stages.size()},
                {"max_transfer_error", max_transfer_error},
                {"max_transfer_mass_defect", max_mass_defect},
                // over all output times, for the invariants of the whole run
                {"max_L2_exact_relative",
                 problem->has_exact_transient() ? nlohmann::json(max_exact)
                                                : nlohmann::json()},
                {"min_P_over_max_P", min_ratio},
                {"initial_min_P_over_max_P", initial_ratio},
                {"stages", stages}};
      if (record.talk())
        std::cout << "  mesh followed the distribution in " << result.stages.size()
                  << " stages; largest transfer error " << std::setprecision(3)
                  << max_transfer_error << "\n";
      return outcome;
    }

    /// Domain truncation: the outer shell of the domain (beyond 80% of the half
    /// width) should carry a negligible share of the answer. For the power-law
    /// tails of heavy-tailed models (kramers-moyal) the relative error of a2 is about 3
    /// times the shell's share of the fourth moment (measured at M = 2:
    /// docs/effect_kramers_moyal.md), so 3e-4 keeps a2 to about 1e-3; 1e-6 of
    /// the probability in the shell bounds the error of T_tr and the mass.
    /// An automatic domain is the code's choice: a warning. A half width the
    /// user set is an error unless Mesh/Accept truncated domain = true
    /// (docs/stability.md); the RunRecord then removes what the run wrote.
    void
    check_domain(RunRecord                 &record,
                 const Scene               &scene,
                 const FokkerPlanckProblem &problem,
                 const Diagnostics         &last)
    {
      constexpr double max_probability = 1e-6, max_fourth_moment = 3e-4;
      if (last.boundary_fourth_moment_share <= max_fourth_moment &&
          last.boundary_probability <= max_probability)
        return;
      std::ostringstream w;
      w << std::setprecision(3);
      const bool user_domain = scene.mesh.half_width > 0;
      if (user_domain && !scene.mesh.accept_truncated_domain)
      {
        w << "Mesh/Domain half width = " << scene.mesh.half_width
          << " is too small for this distribution: the outer 20% of the domain "
             "holds "
          << last.boundary_probability << " of the probability (limit "
          << max_probability << ") and " << last.boundary_fourth_moment_share
          << " of <|V - <V>|^4> (limit " << max_fourth_moment
          << "); enlarge it, set it to 0 (automatic), or set Mesh/Accept "
             "truncated domain = true to accept the truncation error";
        AssertThrow(false, dealii::ExcMessage(w.str()));
      }
      w << "the outer 20% of the velocity domain holds " << last.boundary_probability
        << " of the probability and " << last.boundary_fourth_moment_share
        << " of <|V - <V>|^4>: T_tr and a2 may carry a domain-truncation error "
           "of that order (a few times it for a power-law tail); enlarge "
           "Mesh/Domain half width";
      if (!problem.properties().tail_parameter.empty())
        w << " (or, " << problem.properties().tail_parameter << ")";
      record.warn(w.str());
    }

    /// Resolution: a resolved P stays above -1e-8 of its peak (the invariant
    /// of docs/stability.md), and where the exact Ornstein-Uhlenbeck transient
    /// exists its relative L2 error is the run's own error estimate. A run
    /// that breaks either at the end is under-resolved (e.g. Element degree = 1
    /// at the default 1 cell per thermal speed): a warning with the numbers and
    /// the fix, since a user may want a cheap rough run.
    void
    check_resolution(RunRecord &record, const Scene &scene, const Diagnostics &last)
    {
      constexpr double min_relative_P = -1e-8, max_exact_error = 1e-2;
      const double     ratio    = last.min_P / last.max_P;
      const bool       negative = ratio < min_relative_P;
      // (an evolve run's: the stationary task's t is infinite)
      const bool inaccurate =
          std::isfinite(last.t) && last.L2_exact_relative > max_exact_error;
      if (!negative && !inaccurate)
        return;
      std::ostringstream w;
      w << std::setprecision(3)
        << "the mesh under-resolves P at Discretization/Element "
        << "degree = " << scene.degree
        << " with Mesh/Cells per thermal speed = " << scene.mesh.cells_per_thermal_speed
        << ": ";
      if (negative)
        w << "min P = " << ratio << " of max P (a resolved P stays above "
          << min_relative_P << ")";
      if (inaccurate)
        w << (negative ? ", " : "") << "relative L2 error to the exact transient "
          << last.L2_exact_relative << " (above " << max_exact_error << ")";
      w << "; raise Element degree or Cells per thermal speed (docs/stability.md)";
      record.warn(w.str());
    }

    void
    add_results(nlohmann::json            &summary,
                const Scene               &scene,
                const FokkerPlanckProblem &problem,
                const Outcome             &outcome)
    {
      const Diagnostics &last            = outcome.last;
      const auto        &units           = problem.units();
      const auto         time            = problem.time_settings(scene.time);
      summary["effects"]                 = problem.effect_names();
      summary["T_tr"]                    = last.T_tr;
      summary["mass"]                    = last.mass;
      summary["mass_drift"]              = outcome.max_mass_drift;
      summary["min_P"]                   = last.min_P;
      summary["max_P"]                   = last.max_P;
      summary["negative_mass"]           = last.negative_mass;
      summary["a2"]                      = last.a2;
      summary["mean_velocity"]           = last.mean_velocity;
      summary["energy_balance"]          = last.energy_balance;
      summary["energy_balance_relative"] = last.energy_balance / last.energy_scale;
      summary["L1_stationary"]           = last.L1_stationary;
      summary["L2_stationary"]           = last.L2_stationary;
      summary["L1_exact"]                = number_or_null(last.L1_exact);
      summary["L2_exact"]                = number_or_null(last.L2_exact);
      summary["L2_exact_relative"]       = number_or_null(last.L2_exact_relative);
      summary["t_end"]                   = number_or_null(last.t);
      summary["n_dofs"]                  = problem.n_dofs();
      summary["n_cells"]                 = problem.n_cells();
      summary["degree"]                  = scene.degree;
      summary["unknown"] =
          problem.unknown_kind() == Unknown::density ? "density" : "gaussian-ratio";
      summary["domain_half_width"]            = problem.domain_half_width();
      summary["assembly_time_s"]              = problem.assembly_time_s();
      summary["matrix_entries"]               = problem.n_matrix_entries();
      summary["matrix_entries_pruned"]        = problem.n_pruned_matrix_entries();
      summary["coefficient_time_s"]           = problem.coefficient_time_s();
      summary["stationary_solve_time_s"]      = outcome.solve_seconds;
      summary["boundary_probability"]         = last.boundary_probability;
      summary["boundary_fourth_moment_share"] = last.boundary_fourth_moment_share;
      const auto &stats                       = outcome.stats;
      summary["time_integration"]             = {{"method", time.method},
                                                 {"order", time.order},
                                                 {"preconditioner", time.preconditioner},
                                                 {"steps", stats.n_steps},
                                                 {"rhs_evaluations", stats.n_rhs_evaluations},
                                                 {"linear_solves", stats.n_linear_solves},
                                                 {"factorizations", stats.n_factorizations},
                                                 {"krylov_iterations", stats.n_krylov_iterations},
                                                 {"wall_time_s", stats.wall_time_s}};
      summary["units"]                        = {
                                 {"velocity", units.velocity}, {"time", units.time}, {"T_ref", units.T_ref}};
      summary["snapshots"] = outcome.snapshots;
    }

    nlohmann::json
    run(const Scene &scene, const RunOptions &options, const bool stationary)
    {
      RunRecord record(scene, options);
      Scene     fe_scene = scene;
      fe_scene.progress  = record.progress();
      // Mesh/Adapt in time: stage meshes that follow the distribution; the
      // summary then describes the last stage's mesh and lists the stages.
      const bool adapt =
          !stationary &&
          (scene.mesh.adapt_in_time == "true" ||
           (scene.mesh.adapt_in_time == "auto" && far_from_stationary(fe_scene)));
      std::unique_ptr<FokkerPlanckProblem> staged;
      nlohmann::json                       stages;
      Outcome                              outcome;
      if (adapt)
      {
        record.banner();
        outcome = evolve_in_stages(record, scene, fe_scene, staged, stages);
      }
      const FokkerPlanckProblem &problem =
          adapt ? *staged : *(staged = std::make_unique<FokkerPlanckProblem>(fe_scene));
      if (!adapt)
      {
        announce(record, scene, problem);
        outcome = stationary ? solve_stationary(record, scene, problem)
                             : evolve_in_time(record, scene, problem);
      }
      check_domain(record, scene, problem, outcome.last);
      check_resolution(record, scene, outcome.last);
      add_results(record.summary(), scene, problem, outcome);
      record.summary()["mesh_stages"] = adapt ? stages : nlohmann::json();
      record.add_file("timeseries.csv", outcome.timeseries);
      const double wall    = record.elapsed_seconds();
      const auto   summary = record.finish();
      if (record.talk())
        std::cout << std::setprecision(10) << "granbath: T_tr = " << outcome.last.T_tr
                  << " (Langevin theory " << scene.reference_theory().T_tr
                  << "), a2 = " << outcome.last.a2 << ", mass = " << outcome.last.mass
                  << ", " << problem.n_dofs() << " dofs, " << std::setprecision(3)
                  << wall << " s; results in " << record.directory() << "\n";
      return summary;
    }
  } // namespace

  TaskEntry
  evolve()
  {
    TaskEntry t;
    t.name        = "evolve";
    t.description = "integrates P(V,t) from the initial condition to the end time "
                    "(ARKODE; subsections Initial condition, Time stepping)";
    t.starts_from_initial_condition = true;
    t.validate                      = [](Scene &s)
    {
      warn_if_set(s, {"Monte Carlo"}, "Task = evolve runs no Monte Carlo");
      if (s.mesh.adapt_in_time == "true")
      {
        AssertThrow(s.initial.type == "gaussian",
                    dealii::ExcMessage(
                        "Mesh/Adapt in time = true needs Initial condition/Type = "
                        "gaussian (the first stage's mesh is designed from its mean "
                        "and temperature); set Adapt in time = false or auto"));
        AssertThrow(s.mesh.half_width == 0 && s.mesh.core_half_width == 0,
                    dealii::ExcMessage(
                        "Mesh/Adapt in time = true designs each stage's domain: set "
                        "Mesh/Domain half width = 0 and Mesh/Core half width = 0, or "
                        "Adapt in time = false or auto"));
      }
      if (s.initial.type == "gaussian")
        for (const auto *name : {"Function expression", "Function constants"})
          warn_if_set(s, {"Initial condition", name}, "Type = gaussian");
    };
    t.run = [](const Scene &s, const RunOptions &o) { return run(s, o, false); };
    return t;
  }

  TaskEntry
  stationary()
  {
    TaskEntry t;
    t.name        = "stationary";
    t.description = "solves for the stationary state directly (null space of the "
                    "operator)";
    t.validate    = [](Scene &s)
    {
      warn_if_set(s, {"Monte Carlo"}, "Task = stationary runs no Monte Carlo");
      warn_if_set(s, {"Time stepping"}, "Task = stationary does no time stepping");
      warn_if_set(
          s, {"Initial condition"}, "Task = stationary needs no initial condition");
    };
    t.run = [](const Scene &s, const RunOptions &o) { return run(s, o, true); };
    return t;
  }
} // namespace granbath::tasks
