#include "compare.h"

#include <app/monte_carlo_scene.h>
#include <app/progress.h>
#include <app/tasks/tasks.h>
#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>
#include <solver/correlation.h>
#include <solver/effect_registry.h>
#include <solver/fokker_planck.h>

#include <deal.II/base/exceptions.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

namespace granbath
{
  namespace
  {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();

    const std::vector<std::string> quantity_names = {
        "T_tr", "a2", "decay_rate", "D_tr", "L1"};
    const std::vector<std::string> quantity_labels = {
        "T_tr", "a2", "decay rate -C'(0)/C(0)", "D_tr", "L1 distance to MC histogram"};

    /// E[s]/sigma for the sample standard deviation of n normal values.
    double
    c4(const double n)
    {
      return std::sqrt(2.0 / (n - 1)) *
             std::exp(std::lgamma(n / 2) - std::lgamma((n - 1) / 2));
    }

    /// What the FE gives for one model at one resolution.
    struct FeOutcome
    {
      Diagnostics              diagnostics;
      FeCorrelation            correlation;
      std::vector<double>      bins; ///< probability per histogram bin, outside last
      unsigned int             n_dofs  = 0;
      double                   seconds = 0;
      std::vector<Vec2>        profile_V;
      std::vector<double>      profile_P;
      std::vector<std::string> effects;
      /// The operator has a jump kernel's wide pattern (solver/discrete_operator.h).
      bool nonlocal = false;
    };

    /// \p row: "row 2 of 3 (kramers-moyal), refined", for the progress line.
    template <int dim>
    FeOutcome
    solve_fe(const Scene               &scene,
             const monte_carlo::Result &mc,
             const std::vector<double> &lags,
             const bool                 with_curves,
             const std::string         &row)
    {
      const Stopwatch stopwatch;
      Heartbeat       progress(scene.progress, "compare " + row + ": assembly");
      FokkerPlanckProblem<dim> problem(scene);
      FeOutcome                out;
      progress.set("compare " + row + ": stationary solve, " +
                   std::to_string(problem.n_dofs()) + " dofs");
      const auto h    = problem.stationary_solution();
      out.diagnostics = problem.diagnostics(h, 0.0);
      progress.set("compare " + row + ": velocity autocorrelation");
      out.correlation = fe_velocity_autocorrelation(
          problem, h, with_curves ? lags : std::vector<double>{}, scene.time);
      out.bins = fe_bin_probabilities<dim>(
          problem, h, mc.histogram_half_width, mc.n_histogram_bins);
      out.n_dofs   = problem.n_dofs();
      out.effects  = problem.effect_names();
      out.nonlocal = problem.discrete_operator().near_field() != nullptr;
      if (with_curves)
      {
        // The (V_x, V_y) marginal (P itself in 2D: the Monte Carlo's
        // histogram) along +V_x through the stationary mean, to the domain
        // edge: uniform over the first 12 reference thermal speeds, geometric
        // beyond (the Kramers-Moyal domains reach 1e3 thermal speeds).
        const double vs    = problem.units().velocity;
        const double edge  = problem.domain_half_width() * vs;
        const auto  &mean  = out.diagnostics.mean_velocity;
        const double reach = (edge - std::abs(mean[0])) * (1 - 1e-9);
        const double core  = std::min(reach, 12 * vs);
        for (unsigned int i = 0; i < 240; ++i)
          out.profile_V.push_back(Vec2{{mean[0] + core * i / 240, mean[1]}});
        if (reach > core)
          for (unsigned int i = 0; i <= 160; ++i)
            out.profile_V.push_back(
                Vec2{{mean[0] + core * std::pow(reach / core, i / 160.0), mean[1]}});
        else
          out.profile_V.push_back(Vec2{{mean[0] + reach, mean[1]}});
        out.profile_P = fe_plane_marginal_values<dim>(problem, h, out.profile_V);
      }
      out.seconds = stopwatch.seconds();
      return out;
    }

    FeOutcome
    solve_fe(const Scene               &scene,
             const monte_carlo::Result &mc,
             const std::vector<double> &lags,
             const bool                 with_curves,
             const std::string         &row)
    {
      return scene.physics.dimension == 3
                 ? solve_fe<3>(scene, mc, lags, with_curves, row)
                 : solve_fe<2>(scene, mc, lags, with_curves, row);
    }

    std::string
    format_value(const double value, const double error)
    {
      std::ostringstream s;
      if (!std::isfinite(value))
        return "-";
      if (!(error > 0) || !std::isfinite(error))
      {
        s << std::setprecision(7) << value;
        return s.str();
      }
      // Two significant digits of the error, the value to the same place; FE
      // errors at round-off level are shown in exponent form.
      const int place = static_cast<int>(std::floor(std::log10(error))) - 1;
      if (place < -9 || std::abs(value) < 1e-4 * error)
      {
        s << std::setprecision(7) << value << " ± " << std::setprecision(1)
          << std::scientific << error;
        return s.str();
      }
      const int decimals = std::max(0, -place);
      s << std::fixed << std::setprecision(decimals) << value << " ± " << error;
      return s.str();
    }

    std::string
    format_verdict(const Verdict &v)
    {
      std::ostringstream s;
      s << (v.agrees ? "agrees" : "DISAGREES") << " (z = " << std::fixed
        << std::setprecision(1) << v.z << ")";
      return s.str();
    }

    std::string
    csv_of(const std::vector<double> &t,
           const std::vector<double> &y,
           const std::string         &header)
    {
      std::ostringstream s;
      s << header << "\n" << std::setprecision(16);
      for (std::size_t i = 0; i < t.size(); ++i)
        s << t[i] << ',' << y[i] << '\n';
      return s.str();
    }
  } // namespace

  std::string
  comparison_markdown(const Scene &scene, const Comparison &c)
  {
    std::ostringstream s;
    s << "| quantity | Monte Carlo (exact) |";
    for (const auto &m : c.models)
      s << " FE " << m << " | verdict |";
    s << " Langevin theory |\n|---|---|";
    for (std::size_t i = 0; i < c.models.size(); ++i)
      s << "---|---|";
    s << "---|\n";
    for (std::size_t q = 0; q < c.quantities.size(); ++q)
    {
      const bool l1 = c.quantities[q] == "L1";
      s << "| " << quantity_labels[q] << " | ";
      if (l1)
        s << "noise floor " << format_value(c.monte_carlo[q].value, c.L1_noise_sd);
      else
        s << format_value(c.monte_carlo[q].value, c.monte_carlo[q].error);
      s << " |";
      for (std::size_t m = 0; m < c.models.size(); ++m)
        s << ' ' << format_value(c.fe[m][q].value, c.fe[m][q].error) << " | "
          << format_verdict(c.verdicts[m][q]) << " |";
      s << ' ' << (l1 ? std::string("-") : format_value(c.langevin_theory[q], 0))
        << " |\n";
    }
    const auto &p = scene.physics;
    s << "\nM = " << p.intruder_mass << ", m = " << p.gas_mass
      << ", alpha = " << p.restitution << ", phi = " << p.packing_fraction << ", bath "
      << (scene.bath ? "on" : "off") << ", Enskog "
      << (p.enskog_correction ? "on" : "off")
      << ". Verdict: |FE - MC| <= 3 sigma (L1: L1 - floor <= 3 sigma).\n";
    return s.str();
  }

  nlohmann::json
  comparison_json(const Comparison &c)
  {
    nlohmann::json j;
    j["models"] = c.models;
    for (std::size_t q = 0; q < c.quantities.size(); ++q)
    {
      nlohmann::json row;
      const bool     l1 = c.quantities[q] == "L1";
      if (l1)
        row["monte_carlo"] = {{"noise_floor", c.monte_carlo[q].value},
                              {"noise_sd", c.L1_noise_sd}};
      else
        row["monte_carlo"] = {{"value", c.monte_carlo[q].value},
                              {"stderr", c.monte_carlo[q].error}};
      for (std::size_t m = 0; m < c.models.size(); ++m)
        row[c.models[m]] = {{"value", c.fe[m][q].value},
                            {"error", c.fe[m][q].error},
                            {"z", c.verdicts[m][q].z},
                            {"agrees", c.verdicts[m][q].agrees}};
      if (!l1)
        row["langevin_theory"] = c.langevin_theory[q];
      j[c.quantities[q]] = row;
    }
    return j;
  }

  namespace
  {
    /// The Monte Carlo side of the comparison: its values with their errors,
    /// the L1 noise floor of its histogram (see compare.h) and the bins as
    /// probabilities (outside last).
    void
    set_monte_carlo_reference(const Scene               &scene,
                              const monte_carlo::Result &mc,
                              Comparison                &c,
                              std::vector<double>       &mc_bins)
    {
      const auto mc_value = [](const monte_carlo::Estimate &e) {
        return ComparedValue{e.value, e.error};
      };
      c.quantities  = quantity_names;
      c.monte_carlo = {mc_value(mc.T_tr),
                       mc_value(mc.a2),
                       mc_value(mc.initial_decay_rate),
                       mc_value(mc.D_tr),
                       {}};
      const double bin_area =
          std::pow(2 * mc.histogram_half_width / mc.n_histogram_bins, 2);
      const double unbias = 1.0 / c4(mc.n_batches);
      double       sum_s = 0, sum_s2 = 0;
      mc_bins.assign(mc.histogram.size() + 1, 0.0);
      for (std::size_t b = 0; b < mc.histogram.size(); ++b)
      {
        const double s = mc.histogram_error[b] * bin_area * unbias;
        sum_s += s;
        sum_s2 += s * s;
        mc_bins[b] = mc.histogram[b] * bin_area;
      }
      mc_bins.back()   = mc.histogram_outside_fraction;
      const double k   = 2.0 / M_PI;
      const double c4b = c4(mc.n_batches);
      c.monte_carlo[4] = {std::sqrt(k) * sum_s, 0.0};
      c.L1_noise_sd = std::sqrt(sum_s2 * ((1 - k) + k * (1 - c4b * c4b) / (c4b * c4b)));
      const auto theory = scene.reference_theory();
      c.langevin_theory = {
          theory.T_tr, 0.0, theory.Gamma / theory.intruder_mass, theory.D_tr, nan};
    }

    /// A double in a checkpoint: JSON has no NaN or infinity.
    nlohmann::json
    encode(const double x)
    {
      if (std::isfinite(x))
        return x;
      return std::isnan(x) ? "nan" : x > 0 ? "inf" : "-inf";
    }
    double
    decode(const nlohmann::json &j)
    {
      if (j.is_number())
        return j.get<double>();
      const auto s = j.get<std::string>();
      return s == "nan"   ? nan
             : s == "inf" ? std::numeric_limits<double>::infinity()
                          : -std::numeric_limits<double>::infinity();
    }

    /// The row of model \p m of \p c, its details and files, as checkpoint state.
    nlohmann::json
    row_state(const Comparison                                       &c,
              const std::size_t                                       m,
              const nlohmann::json                                   &fe_details,
              const std::vector<std::pair<std::string, std::string>> &files)
    {
      nlohmann::json values   = nlohmann::json::array(),
                     verdicts = nlohmann::json::array();
      for (const auto &v : c.fe[m])
        values.push_back({encode(v.value), encode(v.error)});
      for (const auto &v : c.verdicts[m])
        verdicts.push_back({encode(v.z), v.agrees});
      nlohmann::json file_json = nlohmann::json::array();
      for (const auto &f : files)
        file_json.push_back({f.first, f.second});
      return {{"model", c.models[m]},
              {"values", values},
              {"verdicts", verdicts},
              {"details", fe_details[c.models[m]]},
              {"files", file_json}};
    }

    /// A row of an interrupted run back into \p c, \p fe_details and \p record.
    void
    restore_row(const nlohmann::json &j,
                RunRecord            &record,
                Comparison           &c,
                nlohmann::json       &fe_details)
    {
      const std::string          model = j.at("model");
      std::vector<ComparedValue> row;
      std::vector<Verdict>       verdict;
      for (const auto &v : j.at("values"))
        row.push_back({decode(v.at(0)), decode(v.at(1))});
      for (const auto &v : j.at("verdicts"))
        verdict.push_back({decode(v.at(0)), v.at(1).get<bool>()});
      c.models.push_back(model);
      c.fe.push_back(row);
      c.verdicts.push_back(verdict);
      fe_details[model] = j.at("details");
      for (const auto &f : j.at("files"))
        record.add_file(f.at(0).get<std::string>(), f.at(1).get<std::string>());
    }

    /// One FE model's row: the scene's resolution and once refined, the
    /// refined values with the change as error bar, and the verdicts. A local
    /// operator is refined in h (twice the cells per thermal speed) in 2D; a
    /// jump kernel's in p (one degree more), because its cost grows with the
    /// square of the dofs where the kernel reaches across the domain (M = 2:
    /// 16x for h, 2.4x for p; docs/effect_boltzmann.md), and so is every
    /// operator in 3D, where h would take 8x the dofs and the direct solve's
    /// fill grows like n^(4/3) (docs/benchmarks.md).
    /// Returns false (and adds nothing) if an interruption stopped the row.
    bool
    compare_model(const Scene                                      &scene,
                  const std::string                                &model,
                  const monte_carlo::Result                        &mc,
                  const std::vector<double>                        &mc_bins,
                  const std::vector<double>                        &lags,
                  RunRecord                                        &record,
                  Comparison                                       &c,
                  nlohmann::json                                   &fe_details,
                  std::vector<std::pair<std::string, std::string>> &files,
                  const std::string                                &row_name)
    {
      Scene coarse_scene     = scene;
      coarse_scene.gas_model = model;
      coarse_scene.progress  = record.progress();
      if (record.talk())
        std::cout << "  FE " << model << ": stationary solve, autocorrelation, bins ..."
                  << std::flush;
      // An interruption inside a solve (the jump-kernel assembly) stops the
      // row as one between the solves does.
      FeOutcome coarse, fine;
      Scene     fine_scene = coarse_scene;
      try
      {
        coarse = solve_fe(coarse_scene, mc, lags, false, row_name);
        if (interrupt_requested())
          return false;
        if (coarse.nonlocal || scene.physics.dimension == 3)
          fine_scene.degree += 1;
        else
          fine_scene.mesh.cells_per_thermal_speed *= 2;
        fine = solve_fe(fine_scene, mc, lags, true, row_name + ", refined");
      }
      catch (const Interrupted &)
      {
        return false;
      }
      if (interrupt_requested())
        return false;
      if (record.talk())
        std::cout << " " << coarse.n_dofs << " and " << fine.n_dofs << " dofs, "
                  << std::setprecision(3) << coarse.seconds + fine.seconds << " s\n"
                  << std::flush;

      const auto l1 = [&](const FeOutcome &o)
      {
        double d = 0;
        for (std::size_t b = 0; b < mc_bins.size(); ++b)
          d += std::abs(o.bins[b] - mc_bins[b]);
        return d;
      };
      const auto pair = [](const double f, const double coarser) {
        return ComparedValue{f, std::abs(f - coarser)};
      };
      std::vector<ComparedValue> row = {
          pair(fine.diagnostics.T_tr, coarse.diagnostics.T_tr),
          pair(fine.diagnostics.a2, coarse.diagnostics.a2),
          pair(fine.correlation.initial_decay_rate,
               coarse.correlation.initial_decay_rate),
          pair(fine.correlation.D_tr, coarse.correlation.D_tr),
          pair(l1(fine), l1(coarse))};
      std::vector<Verdict> verdict;
      for (std::size_t q = 0; q < row.size(); ++q)
      {
        Verdict v;
        if (quantity_names[q] == "L1")
          v.z = (row[q].value - c.monte_carlo[q].value) /
                std::sqrt(c.L1_noise_sd * c.L1_noise_sd + row[q].error * row[q].error);
        else
          v.z = (row[q].value - c.monte_carlo[q].value) /
                std::sqrt(c.monte_carlo[q].error * c.monte_carlo[q].error +
                          row[q].error * row[q].error);
        v.agrees = quantity_names[q] == "L1" ? v.z <= 3 : std::abs(v.z) <= 3;
        verdict.push_back(v);
      }
      c.models.push_back(model);
      c.fe.push_back(row);
      c.verdicts.push_back(verdict);

      fe_details[model] = {
          {"effects", fine.effects},
          {"n_dofs", {coarse.n_dofs, fine.n_dofs}},
          {"cells_per_thermal_speed",
           {coarse_scene.mesh.cells_per_thermal_speed,
            fine_scene.mesh.cells_per_thermal_speed}},
          {"degree", {coarse_scene.degree, fine_scene.degree}},
          {"refinement", fine_scene.degree > coarse_scene.degree ? "p" : "h"},
          {"mass", fine.diagnostics.mass},
          {"min_P", fine.diagnostics.min_P},
          {"negative_mass", fine.diagnostics.negative_mass},
          {"energy_balance", fine.diagnostics.energy_balance},
          {"boundary_probability", fine.diagnostics.boundary_probability},
          {"boundary_fourth_moment_share",
           fine.diagnostics.boundary_fourth_moment_share},
          {"C0", fine.correlation.C0},
          {"C_krylov_error", fine.correlation.C_error},
          {"krylov_dimension", fine.correlation.krylov_dimension},
          {"outside_histogram", fine.bins.back()},
          {"wall_time_s", coarse.seconds + fine.seconds}};
      std::vector<double> profile_x;
      for (const auto &V : fine.profile_V)
        profile_x.push_back(V[0]);
      files = {
          {"fe_autocorrelation_" + model + ".csv",
           csv_of(fine.correlation.t, fine.correlation.C, "t,C")},
          {"fe_profile_" + model + ".csv", csv_of(profile_x, fine.profile_P, "vx,P")}};
      for (const auto &f : files)
        record.add_file(f.first, f.second);
      return true;
    }

    nlohmann::json
    run(const Scene &scene, const RunOptions &options)
    {
      monte_carlo::Settings settings = monte_carlo_settings(scene);
      install_interrupt_handlers();
      RunRecord record(scene, options);
      settings.progress = record.progress();
      // Checkpoints: the Monte Carlo's batches, then the rows done
      // (docs/stability.md, "Interruption and resume").
      set_checkpoints(record, scene, settings);
      nlohmann::json rows = nlohmann::json::array();
      if (const auto &r = record.resumed_state(); !r.is_null() && r.contains("rows"))
        rows = r.at("rows");
      settings.checkpoint = [&](const nlohmann::json &batches) {
        record.checkpoint({{"batches", batches}, {"rows", rows}});
      };
      const std::vector<std::string> models = physics_gas_models();
      std::string                    names;
      for (const auto &m : models)
        names += ' ' + m;
      record.banner(": Monte Carlo (exact master equation) against the FE gas models" +
                    names);
      if (record.talk())
      {
        for (const auto &s : monte_carlo_effect_summaries(scene))
          std::cout << "  Monte Carlo " << s << "\n";
        std::cout << std::flush;
      }

      // 1. The Monte Carlo (it fixes the histogram and the lags).
      const monte_carlo::Result mc = run_scene_monte_carlo(scene, settings);
      if (record.talk())
        std::cout << "  Monte Carlo: " << mc.n_walkers << " walkers, " << mc.collisions
                  << " collisions, " << std::setprecision(3) << mc.wall_seconds
                  << " s\n"
                  << std::flush;
      if (!mc.complete) // the batches done, with their error bars; no rows
      {
        record.summary()["monte_carlo"] = monte_carlo_summary(scene, mc);
        record.add_file("autocorrelation.csv", monte_carlo::autocorrelation_csv(mc));
        record.add_file("histogram.csv", monte_carlo::histogram_csv(mc));
        record.finish_interrupted({{"batches", mc.batches_state}, {"rows", rows}});
      }
      std::vector<double> lags;
      for (std::size_t l = 1; l < mc.lag_time.size(); ++l)
        lags.push_back(mc.lag_time[l]);
      Comparison          c;
      std::vector<double> mc_bins;
      set_monte_carlo_reference(scene, mc, c, mc_bins);

      // 2. The FE models, each at the scene's resolution and once refined
      // (or as an interrupted run left them).
      nlohmann::json fe_details;
      bool           complete = true;
      for (std::size_t m = 0; m < models.size() && complete; ++m)
      {
        if (m < rows.size())
        {
          restore_row(rows[m], record, c, fe_details);
          continue;
        }
        std::vector<std::pair<std::string, std::string>> files;
        complete =
            !interrupt_requested() &&
            compare_model(scene,
                          models[m],
                          mc,
                          mc_bins,
                          lags,
                          record,
                          c,
                          fe_details,
                          files,
                          "row " + std::to_string(m + 1) + " of " +
                              std::to_string(models.size()) + " (" + models[m] + ")");
        if (complete)
        {
          rows.push_back(row_state(c, m, fe_details, files));
          if (record.checkpoint_due())
            record.checkpoint({{"batches", mc.batches_state}, {"rows", rows}});
        }
      }

      // 3. Outputs (of the rows done, if interrupted).
      const std::string table         = comparison_markdown(scene, c);
      record.summary()["comparison"]  = comparison_json(c);
      record.summary()["fe"]          = fe_details;
      record.summary()["monte_carlo"] = monte_carlo_summary(scene, mc);
      record.add_file("autocorrelation.csv", monte_carlo::autocorrelation_csv(mc));
      record.add_file("histogram.csv", monte_carlo::histogram_csv(mc));
      record.add_file("compare.md", table);
      record.add_file("compare.json", comparison_json(c).dump(2) + "\n");
      record.plot("plot_compare.py",
                  {"summary.json", "histogram.csv", "autocorrelation.csv"},
                  "compare.png");
      if (!complete)
        record.finish_interrupted({{"batches", mc.batches_state}, {"rows", rows}});
      const auto summary = record.finish();
      if (record.talk())
        std::cout << "\n"
                  << table << "\ngranbath: results in " << record.place() << " ("
                  << std::setprecision(3) << record.elapsed_seconds() << " s)\n";
      return summary;
    }
  } // namespace

  namespace
  {
    /// The compare task's blocks (app/tasks/compare.cc): one row per
    /// quantity and model; the monte_carlo/ block is the Monte Carlo summary.
    std::vector<std::string>
    compare_quantities()
    {
      auto patterns = scene_block_quantities();
      patterns.insert(patterns.end(),
                      {"comparison/*/*/value",
                       "comparison/*/*/error",
                       "comparison/*/*/stderr",
                       "comparison/*/*/z",
                       "comparison/*/*/noise_floor",
                       "comparison/*/*/noise_sd",
                       "comparison/*/langevin_theory",
                       "solver/*/mass",
                       "solver/*/min_P",
                       "solver/*/negative_mass",
                       "solver/*/energy_balance",
                       "solver/*/boundary_probability",
                       "solver/*/boundary_fourth_moment_share",
                       "solver/*/C0",
                       "solver/*/C_krylov_error",
                       "solver/*/krylov_dimension",
                       "solver/*/outside_histogram",
                       "solver/*/wall_time_s",
                       "solver/*/n_dofs/*",
                       "solver/*/cells_per_thermal_speed/*",
                       "solver/*/degree/*",
                       "wall_time_s"});
      for (const auto &q : monte_carlo_quantities())
        patterns.push_back("monte_carlo/" + q);
      for (const auto &q : scene_block_quantities())
        patterns.push_back("monte_carlo/" + q);
      return patterns;
    }
  } // namespace

  TaskEntry
  tasks::compare()
  {
    TaskEntry t;
    t.name        = "compare";
    t.description = "runs the FE stationary solve with every registered physics gas "
                    "model and the Monte Carlo on the same physics and tabulates "
                    "T_tr, a2, the decay rate of C(t), D_tr and the L1 distance of "
                    "P(V) with error bars and verdicts (docs/comparison.md)";
    t.validate    = [](Scene &s)
    {
      AssertThrow(s.gas_model != "none",
                  dealii::ExcMessage(
                      "Task = compare compares the FE gas models with the Monte "
                      "Carlo, but Effects/Gas model = none turns the gas off. Set "
                      "Effects/Gas model to any gas model (all registered ones are "
                      "compared)."));
      validate_monte_carlo_scene(s);
      warn_if_set(
          s, {"Initial condition"}, "Task = compare solves for stationary states");
    };
    t.dimensions           = {2, 3};
    t.runs_every_gas_model = true;
    t.run                  = run;
    t.quantities           = compare_quantities;
    return t;
  }
} // namespace granbath
