#include "run.h"

#include <solver/compare_task.h>
#include <solver/fokker_planck.h>
#include <solver/monte_carlo_task.h>
#include <solver/output.h>
#include <solver/time_integrator.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <unistd.h>

namespace granbath
{
  namespace
  {
    std::string
    csv_header()
    {
      return "t,t_relaxation,mass,mean_vx,mean_vy,T_tr,a2,min_P,negative_mass,"
             "L1_stationary,L2_stationary,L1_exact,L2_exact,L2_exact_relative\n";
    }

    std::string
    csv_row(const Diagnostics &d, const double t_scaled)
    {
      std::ostringstream s;
      s << std::setprecision(16) << d.t << ',' << t_scaled << ',' << d.mass << ','
        << d.mean_velocity[0] << ',' << d.mean_velocity[1] << ',' << d.T_tr << ','
        << d.a2 << ',' << d.min_P << ',' << d.negative_mass << ',' << d.L1_stationary
        << ',' << d.L2_stationary << ',' << d.L1_exact << ',' << d.L2_exact << ','
        << d.L2_exact_relative << '\n';
      return s.str();
    }

    /// JSON has no NaN: absent values become null.
    nlohmann::json
    number_or_null(const double x)
    {
      return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
    }

    /// Rate-limited progress line on stderr.
    class Progress
    {
    public:
      Progress(const bool enabled, const double t_end)
          : enabled(enabled), t_end(t_end), start(std::chrono::steady_clock::now()),
            last(start), tty(isatty(STDERR_FILENO))
      {
      }
      void
      update(const double t, const long steps)
      {
        const auto   now     = std::chrono::steady_clock::now();
        const double elapsed = std::chrono::duration<double>(now - start).count();
        if (!enabled || std::chrono::duration<double>(now - last).count() < 1.0)
          return;
        last              = now;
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
      bool                                  enabled;
      double                                t_end;
      std::chrono::steady_clock::time_point start, last;
      bool                                  tty;
      bool                                  printed = false;
    };
  } // namespace

  nlohmann::json
  theory_summary(const Scene &scene)
  {
    const auto  gas    = scene.gas_state();
    const auto  theory = scene.reference_theory();
    const auto &p      = scene.physics;
    return {{"T_g", gas.T_g},
            {"chi", gas.chi},
            {"g2", gas.g2},
            {"omega0", theory.omega0},
            {"gamma_g", theory.gamma_g},
            {"gamma_b", theory.gamma_b},
            {"Gamma", theory.Gamma},
            {"T_g_prime", theory.T_g_prime},
            {"T_tr", theory.T_tr},
            {"D_tr", theory.D_tr},
            {"relaxation_time", theory.relaxation_time()},
            {"omega",
             scene.gas_model == "none"
                 ? 0.0
                 : gas.chi * std::sqrt(2 * M_PI) *
                       std::sqrt(gas.T_g / p.gas_mass + theory.T_tr / p.intruder_mass)},
            {"mean_velocity", theory.mean_velocity}};
  }

  nlohmann::json
  physics_summary(const Scene &scene)
  {
    const auto &p = scene.physics;
    return {{"M", p.intruder_mass},
            {"m", p.gas_mass},
            {"R", p.intruder_radius},
            {"r", p.gas_radius},
            {"alpha", p.restitution},
            {"phi", p.packing_fraction},
            {"T_b", p.bath_temperature},
            {"gamma_b", p.bath_drag},
            {"u", p.gas_mean_velocity},
            {"enskog", p.enskog_correction},
            {"bath", scene.bath},
            {"gas_model", scene.gas_model}};
  }

  std::string
  prepare_run_directory(const Scene &scene, const RunOptions &options)
  {
    const bool        from_command_line = !options.output_directory.empty();
    const std::string directory =
        from_command_line ? options.output_directory : scene.output.directory;
    prepare_output_directory(directory,
                             from_command_line ? "--output" : "Output/Directory");
    return directory;
  }

  nlohmann::json
  run_scene(const Scene &scene, const RunOptions &options)
  {
    if (scene.task == Task::monte_carlo)
      return run_monte_carlo_task(scene, options);
    if (scene.task == Task::compare)
      return run_compare_task(scene, options);

    const auto        wall_start = std::chrono::steady_clock::now();
    const std::string directory  = prepare_run_directory(scene, options);

    FokkerPlanckProblem problem(scene);
    const auto          theory = scene.reference_theory();
    const auto          gas    = scene.gas_state();
    const auto         &units  = problem.units();

    if (!options.quiet)
    {
      std::cout << "granbath: scene "
                << (scene.file.empty() ? "(in memory)" : scene.file) << ", task "
                << scene.task_name << "\n";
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
                << ", assembly " << problem.assembly_time_s() << " s\n";
    }

    std::string               timeseries = csv_header();
    Diagnostics               last{};
    TimeIntegrationStatistics stats;
    double                    max_mass_drift = 0, initial_mass = 0;
    dealii::Vector<double>    h;
    std::vector<std::string>  snapshots;

    const auto snapshot =
        [&](const dealii::Vector<double> &state, const unsigned int index)
    {
      if (!scene.output.snapshots)
        return;
      std::ostringstream name;
      name << "P-" << std::setw(4) << std::setfill('0') << index << ".vtu";
      const std::string path = (std::filesystem::path(directory) / name.str()).string();
      problem.write_vtu(state, path + ".tmp");
      std::filesystem::rename(path + ".tmp", path);
      snapshots.push_back(name.str());
    };

    double solve_seconds = 0;
    if (scene.task == Task::stationary)
    {
      const auto solve_start = std::chrono::steady_clock::now();
      h                      = problem.stationary_solution();
      solve_seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start)
              .count();
      last   = problem.diagnostics(h, 0.0);
      last.t = std::numeric_limits<double>::infinity();
      timeseries += csv_row(last, std::numeric_limits<double>::infinity());
      snapshot(h, 0);
    }
    else
    {
      h                  = problem.initial_condition();
      const double t_end = scene.time.end_time;
      const double interval =
          scene.time.output_interval > 0 ? scene.time.output_interval : t_end;
      std::vector<double> times;
      for (unsigned int k = 1; k * interval < t_end * (1 - 1e-12); ++k)
        times.push_back(k * interval);
      if (t_end > 0)
        times.push_back(t_end);
      Progress     progress(scene.output.progress && !options.quiet, t_end);
      unsigned int index = 0;
      stats              = integrate_linear_system(
          problem.mass_matrix(),
          problem.operator_matrix(),
          scene.time,
          problem.dof_weights(),
          0.0,
          times,
          h,
          [&](const double                     t,
              const dealii::Vector<double>    &y,
              const TimeIntegrationStatistics &s)
          {
            last = problem.diagnostics(y, t);
            if (index == 0)
              initial_mass = last.mass;
            max_mass_drift = std::max(
                max_mass_drift, std::abs(last.mass - initial_mass) / initial_mass);
            timeseries += csv_row(last, t);
            snapshot(y, index++);
            progress.update(t, s.n_steps);
          });
    }

    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start)
            .count();
    // Domain truncation: the outer shell of the domain (beyond 80% of the half
    // width) should carry a negligible share of the answer. For the power-law
    // tails of the kramers-moyal model the relative error of a2 is about 3
    // times the shell's share of the fourth moment (measured at M = 2:
    // docs/effect_kramers_moyal.md), so 3e-4 keeps a2 to about 1e-3; 1e-6 of
    // the probability in the shell bounds the error of T_tr and the mass.
    std::vector<std::string> warnings = scene.warnings;
    if (last.boundary_fourth_moment_share > 3e-4 || last.boundary_probability > 1e-6)
    {
      std::ostringstream w;
      w << std::setprecision(3) << "the outer 20% of the velocity domain holds "
        << last.boundary_probability << " of the probability and "
        << last.boundary_fourth_moment_share
        << " of <|V - <V>|^4>: T_tr and a2 may carry a domain-truncation error "
           "of that order (a few times it for a power-law tail); enlarge "
           "Mesh/Domain half width (or, for kramers-moyal, lower "
           "Effects/Kramers-Moyal/Domain tail tolerance)";
      warnings.push_back(w.str());
      std::cerr << "granbath: warning: " << w.str() << "\n";
    }

    nlohmann::json summary;
    summary["scene"]                   = scene.file;
    summary["task"]                    = scene.task_name;
    summary["effects"]                 = problem.effect_names();
    summary["T_tr"]                    = last.T_tr;
    summary["mass"]                    = last.mass;
    summary["mass_drift"]              = max_mass_drift;
    summary["min_P"]                   = last.min_P;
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
    summary["coefficient_time_s"]           = problem.coefficient_time_s();
    summary["stationary_solve_time_s"]      = solve_seconds;
    summary["boundary_probability"]         = last.boundary_probability;
    summary["boundary_fourth_moment_share"] = last.boundary_fourth_moment_share;
    summary["wall_time_s"]                  = wall;
    summary["time_integration"]             = {{"method", scene.time.method},
                                               {"order", scene.time.order},
                                               {"preconditioner", scene.time.preconditioner},
                                               {"steps", stats.n_steps},
                                               {"rhs_evaluations", stats.n_rhs_evaluations},
                                               {"linear_solves", stats.n_linear_solves},
                                               {"factorizations", stats.n_factorizations},
                                               {"krylov_iterations", stats.n_krylov_iterations},
                                               {"wall_time_s", stats.wall_time_s}};
    summary["units"]                        = {
                               {"velocity", units.velocity}, {"time", units.time}, {"T_ref", units.T_ref}};
    summary["physics"]   = physics_summary(scene);
    summary["theory"]    = theory_summary(scene);
    summary["warnings"]  = warnings;
    summary["snapshots"] = snapshots;

    namespace fs = std::filesystem;
    write_file_atomically((fs::path(directory) / "timeseries.csv").string(),
                          timeseries);
    std::ostringstream prm_text;
    scene.parameters->print_parameters(prm_text, dealii::ParameterHandler::ShortPRM);
    write_file_atomically((fs::path(directory) / "parameters.prm").string(),
                          prm_text.str());
    write_file_atomically((fs::path(directory) / "summary.json").string(),
                          summary.dump(2) + "\n");

    if (!options.quiet)
      std::cout << std::setprecision(10) << "granbath: T_tr = " << last.T_tr
                << " (Langevin theory " << theory.T_tr << "), a2 = " << last.a2
                << ", mass = " << last.mass << ", " << problem.n_dofs() << " dofs, "
                << std::setprecision(3) << wall << " s; results in " << directory
                << "\n";
    return summary;
  }
} // namespace granbath
