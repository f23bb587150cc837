// Task = evolve and Task = stationary: the FE problem of the scene's active
// effects, evolved in time from the initial condition (ARKODE) or solved for
// its stationary state directly; summary.json, timeseries.csv, optional VTU
// snapshots.

#include <app/output.h>
#include <app/progress.h>
#include <app/tasks/tasks.h>
#include <kernels/interrupt.h>
#include <solver/accuracy.h>
#include <solver/adaptive_evolution.h>
#include <solver/density_map.h>
#include <solver/fokker_planck.h>
#include <solver/scene_solve.h>
#include <solver/time_integrator.h>

#include <cmath>
#include <exception>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <unistd.h>
#include <utility>

namespace granbath::tasks
{
  namespace
  {
    /// The timeseries' columns: the mean velocity's d components.
    std::string
    csv_header(const unsigned int dimension)
    {
      return std::string("t,t_relaxation,mass,mean_vx,mean_vy,") +
             (dimension == 3 ? "mean_vz," : "") +
             "T_tr,a2,min_P,negative_mass,L1_stationary,L2_stationary,L1_exact,"
             "L2_exact,L2_exact_relative,max_P\n";
    }

    /// A CSV field: empty for an absent value (NaN: no exact solution), so
    /// that no output holds a NaN (docs/stability.md).
    std::string
    field(const double x)
    {
      if (std::isnan(x))
        return "";
      std::ostringstream s;
      s << std::setprecision(17) << x;
      return s.str();
    }

    std::string
    csv_row(const Diagnostics &d, const double t_scaled)
    {
      // 17 digits: every double round-trips (the interrupted run's t_end in
      // summary.json equals the last row's t).
      std::ostringstream s;
      s << std::setprecision(17) << d.t << ',' << t_scaled << ',' << d.mass << ',';
      for (const double u : d.mean_velocity)
        s << u << ',';
      s << d.T_tr << ',' << d.a2 << ',' << d.min_P << ',' << d.negative_mass << ','
        << d.L1_stationary << ',' << d.L2_stationary << ',' << field(d.L1_exact) << ','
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
        if (!enabled || elapsed - last < (tty ? 1.0 : 5.0))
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

    /// The integration's work: counts and where its time went (summary.json's
    /// time_integration block and the checkpoint share these keys).
    nlohmann::json
    work_json(const TimeIntegrationStatistics &s)
    {
      return {{"steps", s.n_steps},
              {"rhs_evaluations", s.n_rhs_evaluations},
              {"linear_solves", s.n_linear_solves},
              {"factorizations", s.n_factorizations},
              {"krylov_iterations", s.n_krylov_iterations},
              {"mass_solves", s.n_mass_solves},
              {"wall_time_s", s.wall_time_s},
              {"factorization_time_s", s.factorization_time_s},
              {"linear_solve_time_s", s.linear_solve_time_s},
              {"mass_solve_time_s", s.mass_solve_time_s}};
    }

    /// The work plus the state a continued integration starts from.
    nlohmann::json
    statistics_json(const TimeIntegrationStatistics &s)
    {
      nlohmann::json j      = work_json(s);
      j["next_step"]        = s.next_step;
      j["factorized_gamma"] = s.factorized_gamma;
      return j;
    }

    TimeIntegrationStatistics
    statistics_from_json(const nlohmann::json &j)
    {
      TimeIntegrationStatistics s;
      s.n_steps              = j.at("steps");
      s.n_rhs_evaluations    = j.at("rhs_evaluations");
      s.n_linear_solves      = j.at("linear_solves");
      s.n_factorizations     = j.at("factorizations");
      s.n_krylov_iterations  = j.at("krylov_iterations");
      s.wall_time_s          = j.at("wall_time_s");
      s.n_mass_solves        = j.value("mass_solves", 0L);
      s.factorization_time_s = j.value("factorization_time_s", 0.0);
      s.linear_solve_time_s  = j.value("linear_solve_time_s", 0.0);
      s.mass_solve_time_s    = j.value("mass_solve_time_s", 0.0);
      s.next_step            = j.at("next_step");
      s.factorized_gamma     = j.at("factorized_gamma");
      return s;
    }

    nlohmann::json
    to_json(const EvolutionStage &st)
    {
      return {{"t_start", st.t_start},
              {"t_end", st.t_end},
              {"n_dofs", st.n_dofs},
              {"n_cells", st.n_cells},
              {"degree", st.degree},
              {"start_mean", std::vector<double>(st.start.begin(), st.start.end() - 1)},
              {"start_width", st.start.back()},
              {"transfer_error", st.transfer_error},
              {"transfer_mass_defect", st.transfer_mass_defect},
              {"assembly_time_s", st.assembly_time_s},
              {"steps", st.n_steps},
              {"design_from", st.from},
              {"design_to", st.to},
              {"weight", weight_choice_word(st.weight)}};
    }

    EvolutionStage
    stage_from_json(const nlohmann::json &j)
    {
      EvolutionStage st;
      st.t_start = j.at("t_start");
      st.t_end   = j.at("t_end");
      st.n_dofs  = j.at("n_dofs");
      st.n_cells = j.at("n_cells");
      st.degree  = j.value("degree", 0u);
      st.start   = j.at("start_mean").get<std::vector<double>>();
      st.start.push_back(j.at("start_width").get<double>());
      st.transfer_error       = j.at("transfer_error");
      st.transfer_mass_defect = j.at("transfer_mass_defect");
      st.assembly_time_s      = j.at("assembly_time_s");
      st.n_steps              = j.at("steps");
      st.from                 = j.at("design_from").get<std::vector<double>>();
      st.to                   = j.at("design_to").get<std::vector<double>>();
      st.weight               = parse_weight_choice(j.value("weight", std::string()));
      return st;
    }

    /// A staged run's part of the evolve checkpoint: where it stands
    /// (solver/adaptive_evolution.h, StagedState: the stages so far, the current
    /// one's design and start, the counts) and the running extremes.
    nlohmann::json
    staged_json(const StagedState &s, const StagedExtremes &e)
    {
      nlohmann::json stages = nlohmann::json::array();
      for (const auto &st : s.stages)
        stages.push_back(to_json(st));
      return {{"t", s.t},
              {"stages", stages},
              {"completed", statistics_json(s.completed)},
              {"stage", statistics_json(s.stage)},
              {"max_L2_exact_relative", e.max_exact},
              {"min_P_over_max_P", e.min_ratio},
              {"initial_min_P_over_max_P", e.initial_ratio}};
    }

    /// The evolve checkpoint: everything at the last output time (JSON
    /// doubles round-trip exactly), on one mesh or ("staged") on stage
    /// meshes, with the task's timeseries and snapshots so far.
    nlohmann::json
    evolve_state(const EvolutionState           &s,
                 const std::string              &timeseries,
                 const std::vector<std::string> &snapshots)
    {
      nlohmann::json state = {{"t", s.t},
                              {"n_observed", s.n_observed},
                              {"initial_mass", s.initial_mass},
                              {"max_mass_drift", s.max_mass_drift},
                              {"statistics", statistics_json(s.stats)},
                              {"timeseries", timeseries},
                              {"snapshots", snapshots},
                              {"y", std::vector<double>(s.y.begin(), s.y.end())}};
      if (s.staged)
        state["staged"] = staged_json(s.where, s.extremes);
      return state;
    }

    /// The evolution state of an evolve checkpoint (evolve_state()).
    EvolutionState
    evolution_state_from(const nlohmann::json &r)
    {
      EvolutionState s;
      s.t              = r.at("t");
      s.n_observed     = r.at("n_observed");
      s.initial_mass   = r.at("initial_mass");
      s.max_mass_drift = r.at("max_mass_drift");
      s.stats          = statistics_from_json(r.at("statistics"));
      const auto y     = r.at("y").get<std::vector<double>>();
      s.y.reinit(y.size());
      std::copy(y.begin(), y.end(), s.y.begin());
      if (!r.contains("staged"))
        return s;
      const auto &j = r.at("staged");
      s.staged      = true;
      s.where.t     = j.at("t");
      for (const auto &st : j.at("stages"))
        s.where.stages.push_back(stage_from_json(st));
      s.where.completed        = statistics_from_json(j.at("completed"));
      s.where.stage            = statistics_from_json(j.at("stage"));
      s.extremes.max_exact     = j.at("max_L2_exact_relative");
      s.extremes.min_ratio     = j.at("min_P_over_max_P");
      s.extremes.initial_ratio = j.at("initial_min_P_over_max_P");
      return s;
    }

    template <int dim>
    void
    announce(const RunRecord                &record,
             const Scene                    &scene,
             const FokkerPlanckProblem<dim> &problem)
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
                << " thermal speeds, unknown " << problem.unknown_description() << ", "
                << problem.n_matrix_entries() << " matrix entries, assembly "
                << problem.assembly_time_s() << " s\n";
    }

    /// VTU snapshot \p index of \p state, when the scene asks for snapshots.
    template <int dim>
    void
    snapshot(const RunRecord                &record,
             const Scene                    &scene,
             const FokkerPlanckProblem<dim> &problem,
             const dealii::Vector<double>   &state,
             std::vector<std::string>       &snapshots)
    {
      // In memory the result holds P at the mesh's points instead (add_plot).
      if (!scene.output.snapshots || record.in_memory_only())
        return;
      std::ostringstream name;
      name << "P-" << std::setw(4) << std::setfill('0') << snapshots.size() << ".vtu";
      const std::string path = record.path(name.str());
      problem.write_vtu(state, path + ".tmp");
      std::filesystem::rename(path + ".tmp", path);
      snapshots.push_back(name.str());
    }

    /// ", Relative tolerance RTOL" for an evolve, nothing for a stationary
    /// solve (it has no time stepping).
    std::string
    tolerance_text(const bool stationary, const double rtol)
    {
      std::ostringstream t;
      if (!stationary)
        t << std::setprecision(3) << ", Relative tolerance " << rtol;
      return t.str();
    }

    /// The run's view of the solve (solver/scene_solve.h): the banner, the
    /// timeseries and VTU snapshots of every output time, the checkpoints and
    /// the progress lines.
    template <int dim> class RecordObserver : public SolveObserver<dim>
    {
    public:
      RecordObserver(RunRecord   &record_,
                     const Scene &scene_,
                     const bool   stationary_,
                     const double target_)
          : record(record_), scene(scene_), stationary(stationary_), target(target_)
      {
      }

      std::string              timeseries = csv_header(dim);
      std::vector<std::string> snapshots;

      void
      level_started(const unsigned int level_) override
      {
        level = level_;
        record.set_checkpoint_context({{"accuracy_level", level}});
        // Each level writes its own timeseries; the first continues the
        // checkpoint's.
        timeseries = csv_header(dim);
        snapshots.clear();
        if (const auto &r = record.resumed_state();
            level == 0 && !stationary && !r.is_null())
        {
          timeseries = r.at("timeseries").get<std::string>();
          snapshots  = r.at("snapshots").get<std::vector<std::string>>();
        }
        progress.emplace(record.progress(), scene.time.end_time);
      }

      void
      problem_ready(const FokkerPlanckProblem<dim> *problem) override
      {
        if (problem != nullptr)
          announce(record, scene, *problem);
        else
          record.banner();
      }

      void
      initial_projection_limited(const PositiveProjectionReport &p,
                                 const double T_tr_projection) override
      {
        if (record.talk())
          std::cout << std::setprecision(3)
                    << "  initial condition: projection limited to P >= 0 (min P was "
                    << p.min_P_over_max_P_before
                    << " of max P; mass kept), T_tr(0) = " << T_tr_projection
                    << " against the initial density's " << p.T_tr_function << "\n";
      }

      dealii::Vector<double>
      stationary_solve(const unsigned int                             n_dofs,
                       const std::function<dealii::Vector<double>()> &solve) override
      {
        const Heartbeat heartbeat(
            record.progress(), "stationary solve, " + std::to_string(n_dofs) + " dofs");
        return solve();
      }

      void
      stationary_state(const FokkerPlanckProblem<dim> &problem,
                       const dealii::Vector<double>   &h,
                       const Diagnostics              &d) override
      {
        timeseries += csv_row(d, std::numeric_limits<double>::infinity());
        snapshot(record, scene, problem, h, snapshots);
      }

      void
      output_time(const FokkerPlanckProblem<dim> &problem,
                  const EvolutionState           &state,
                  const Diagnostics              &d) override
      {
        timeseries += csv_row(d, state.t);
        snapshot(record, scene, problem, state.y, snapshots);
        if (record.checkpoint_due())
          record.checkpoint(evolve_state(state, timeseries, snapshots));
        progress->update(state.t, state.stats.n_steps);
      }

      void
      stages_done(const std::vector<EvolutionStage> &stages,
                  const double                       max_transfer_error) override
      {
        if (record.talk())
          std::cout << "  mesh followed the distribution in " << stages.size()
                    << " stages; largest transfer error " << std::setprecision(3)
                    << max_transfer_error << "\n";
      }

      void
      next_level(const AccuracyLevel &solved,
                 const TargetQuantity worst,
                 const double         error,
                 const Resolution    &next) override
      {
        progress.reset();
        if (record.talk())
          std::cout << std::setprecision(3) << "granbath: level " << level + 1 << ": "
                    << solved.n_dofs << " dofs, relative error of "
                    << target_quantity_key(worst) << " " << error << " > " << target
                    << "; next: Cells per thermal speed "
                    << next.cells_per_thermal_speed << ", degree " << next.degree
                    << tolerance_text(stationary, next.relative_tolerance) << "\n";
      }

    private:
      RunRecord              &record;
      const Scene            &scene;
      const bool              stationary;
      const double            target;
      unsigned int            level = 0;
      std::optional<Progress> progress;
    };

    /// Domain truncation: the outer shell of the domain (beyond 80% of the half
    /// width) should carry a negligible share of the answer. For the power-law
    /// tails of heavy-tailed models (kramers-moyal) the relative error of a2 is about 3
    /// times the shell's share of the fourth moment (measured at M = 2:
    /// docs/effect_kramers_moyal.md), so 3e-4 keeps a2 to about 1e-3; 1e-6 of
    /// the probability in the shell bounds the error of T_tr and the mass.
    /// An automatic domain is the code's choice: a warning. A half width the
    /// user set is an error unless Mesh/Accept truncated domain = true
    /// (docs/stability.md); the RunRecord then removes what the run wrote.
    template <int dim>
    void
    check_domain(RunRecord                      &record,
                 const FeSettings               &scene,
                 const FokkerPlanckProblem<dim> &problem,
                 const Diagnostics              &last)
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
    check_resolution(RunRecord         &record,
                     const FeSettings  &scene,
                     const Diagnostics &last)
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

    /// The initial condition on the mesh: a step in a function start (or a
    /// Gaussian narrower than the cells) is not resolved, and the limited
    /// projection (P >= 0, mass kept) moves its moments by about the cut
    /// cells' share (docs/stability.md, "A discontinuous start"). Above 1e-3
    /// of T_tr: a warning with the numbers and the fix.
    template <int dim>
    void
    check_initial_projection(RunRecord                &record,
                             const FeSettings         &scene,
                             const SceneSolution<dim> &outcome)
    {
      constexpr double max_relative = 1e-3;
      const auto      &p            = outcome.initial_projection;
      if (!p)
        return;
      const double relative =
          std::abs(outcome.initial_T_tr - p->T_tr_function) / p->T_tr_function;
      if (!(relative > max_relative))
        return;
      std::ostringstream w;
      w << std::setprecision(3)
        << "the mesh does not resolve the initial condition: its "
        << (p->limited ? "projection, limited to P >= 0, " : "projection ")
        << "has T_tr(0) = " << outcome.initial_T_tr << " against the initial density's "
        << p->T_tr_function << " (relative " << relative << ", above " << max_relative
        << "); raise Mesh/Cells per thermal speed (now "
        << scene.mesh.cells_per_thermal_speed << ")";
      record.warn(w.str());
    }

    template <int dim>
    void
    add_results(nlohmann::json                 &summary,
                const SceneSolution<dim>       &outcome,
                const std::vector<std::string> &snapshots)
    {
      const FeSettings               &scene   = outcome.settings;
      const FokkerPlanckProblem<dim> &problem = *outcome.problem;
      const Diagnostics              &last    = outcome.last;
      const auto                     &units   = problem.units();
      const auto                      time    = problem.time_settings(scene.time);
      summary["effects"]                      = problem.effect_names();
      summary["T_tr"]                         = last.T_tr;
      summary["mass"]                         = last.mass;
      summary["mass_drift"]                   = outcome.evolution.max_mass_drift;
      summary["min_P"]                        = last.min_P;
      summary["max_P"]                        = last.max_P;
      summary["negative_mass"]                = last.negative_mass;
      summary["a2"]                           = last.a2;
      summary["mean_velocity"]                = last.mean_velocity;
      summary["energy_balance"]               = last.energy_balance;
      summary["energy_balance_relative"]      = last.energy_balance / last.energy_scale;
      summary["L1_stationary"]                = last.L1_stationary;
      summary["L2_stationary"]                = last.L2_stationary;
      summary["L1_exact"]                     = number_or_null(last.L1_exact);
      summary["L2_exact"]                     = number_or_null(last.L2_exact);
      summary["L2_exact_relative"]            = number_or_null(last.L2_exact_relative);
      summary["t_end"]                        = number_or_null(last.t);
      summary["n_dofs"]                       = problem.n_dofs();
      summary["n_cells"]                      = problem.n_cells();
      summary["degree"]                       = scene.degree;
      summary["unknown"]                      = unknown_word(problem.unknown_kind());
      summary["domain_half_width"]            = problem.domain_half_width();
      summary["assembly_time_s"]              = problem.assembly_time_s();
      summary["matrix_entries"]               = problem.n_matrix_entries();
      summary["matrix_entries_pruned"]        = problem.n_pruned_matrix_entries();
      summary["memory_estimate_bytes"]        = problem.memory_estimate().bytes;
      summary["coefficient_time_s"]           = problem.coefficient_time_s();
      summary["stationary_solve_time_s"]      = outcome.solve_seconds;
      // Discretization/Stationary solver as resolved, and GMRES's iterations.
      summary["stationary_solver"] =
          problem.stationary_solve_is_iterative() ? "iterative" : "direct";
      summary["stationary_iterations"]        = problem.stationary_iterations();
      summary["boundary_probability"]         = last.boundary_probability;
      summary["boundary_fourth_moment_share"] = last.boundary_fourth_moment_share;
      nlohmann::json work                     = work_json(outcome.evolution.stats);
      work["method"] = choice_word(time.method, TimeSteppingSettings::method_words);
      work["order"]  = time.order;
      work["step_controller"] = choice_word(
          time.step_controller, TimeSteppingSettings::step_controller_words);
      work["preconditioner"] =
          choice_word(time.preconditioner, TimeSteppingSettings::preconditioner_words);
      summary["time_integration"] = work;
      if (const auto &p = outcome.initial_projection)
        summary["initial_projection"] = {
            {"limited", p->limited},
            {"min_P_over_max_P", p->min_P_over_max_P_before},
            {"negative_coefficients", p->negative_coefficients},
            {"min_coefficient_over_max", p->min_relative_before},
            {"limiter_passes", p->iterations},
            {"flux_held_back", p->flux_held_back},
            {"T_tr_function", p->T_tr_function},
            {"T_tr_projection", outcome.initial_T_tr}};
      else
        summary["initial_projection"] = nullptr;
      summary["units"] = {
          {"velocity", units.velocity}, {"time", units.time}, {"T_ref", units.T_ref}};
      summary["snapshots"] = snapshots;
    }

    /// The run's core, where the plots look: its mean velocity and thermal
    /// speed sqrt(T_tr/M) (physical units).
    template <int dim> struct Core
    {
      Core(const FokkerPlanckProblem<dim> &problem, const Diagnostics &last)
          : v_run(std::sqrt(last.T_tr / problem.units().M))
      {
        std::copy(last.mean_velocity.begin(), last.mean_velocity.end(), mean.begin());
      }
      Vec<dim> mean;
      double   v_run;
    };

    /// P_map.csv: 65 x 65 points over 5 thermal speeds around the mean
    /// (about 200 KB; in 3D the plane through the mean).
    template <int dim>
    std::string
    core_map_csv(const DensityEvaluator<dim> &P, const Core<dim> &core)
    {
      return density_map_csv(density_map<dim>(P, core.mean, 5 * core.v_run, 65));
    }

    /// P at the mesh's points and, for an evolve, on the grid a stationary
    /// run's P_map.csv has: what the in-memory result (the Python module)
    /// holds beyond the files.
    template <int dim>
    void
    add_memory_densities(RunRecord                      &record,
                         const FokkerPlanckProblem<dim> &problem,
                         const dealii::Vector<double>   &h,
                         const Diagnostics              &last,
                         const bool                      stationary)
    {
      record.add_memory_file("P_points.csv", support_point_density_csv(problem, h));
      if (!stationary)
        record.add_memory_file(
            "P_map.csv",
            core_map_csv(DensityEvaluator<dim>(problem, h), Core<dim>(problem, last)));
    }

    /// P_slice.csv (evolve: with the initial condition; stationary: with
    /// P_map.csv and P_radial.csv about the run's mean velocity) and the
    /// run's PNG drawn from them (docs/plots.md).
    template <int dim>
    void
    add_plot(RunRecord                      &record,
             const FokkerPlanckProblem<dim> &problem,
             const dealii::Vector<double>   &h,
             const Diagnostics              &last,
             const bool                      stationary,
             const bool                      staged)
    {
      if (record.captures())
        add_memory_densities(record, problem, h, last, stationary);
      const DensitySlice slice = problem.density_slice(h);
      if (stationary)
      {
        record.add_file("P_slice.csv", density_slice_csv(slice));
        // The radial profile over 8 thermal speeds of the core (161 radii;
        // 128 angles in 2D: the trapezoid rule's angular mean is exact for
        // the Fourier modes of order below 128; in 3D 32 azimuths by 16
        // polar angles, 512 directions, which keeps the profile's
        // evaluations near 1e5).
        const DensityEvaluator<dim> P(problem, h);
        const Core<dim>             core(problem, last);
        const double                M = problem.units().M;
        record.add_file("P_map.csv", core_map_csv(P, core));
        record.add_file("P_radial.csv",
                        radial_profile_csv(radial_profile<dim>(P,
                                                               core.mean,
                                                               8 * core.v_run,
                                                               161,
                                                               dim == 2 ? 128 : 32,
                                                               M,
                                                               last.T_tr,
                                                               problem.units().T_ref)));
        record.plot("plot_stationary.py",
                    {"summary.json", "P_slice.csv", "P_map.csv", "P_radial.csv"},
                    "stationary.png");
        return;
      }
      // On stage meshes the last stage's mesh need not hold the start at all
      // (an offset cold start has moved off it): the end slice alone.
      if (staged)
        record.add_file("P_slice.csv", density_slice_csv(slice));
      else
      {
        const DensitySlice initial = problem.density_slice(problem.initial_condition());
        record.add_file("P_slice.csv", density_slice_csv(slice, &initial));
      }
      record.plot("plot_evolve.py",
                  {"summary.json", "timeseries.csv", "P_slice.csv"},
                  "evolve.png");
    }

    void
    validate_accuracy(Scene &scene)
    {
      const auto a = AccuracySettings::parse_parameters(scene.parameters);
      if (a.targeted())
      {
        AssertThrow(a.estimate != AccuracySettings::Estimate::off,
                    dealii::ExcMessage(
                        "Accuracy/Target relative error needs the error estimate: "
                        "set Accuracy/Error estimate = auto or on (or the target to "
                        "0)"));
        AssertThrow(!a.quantities.empty(),
                    dealii::ExcMessage("Accuracy/Target quantities is empty: name at "
                                       "least one of T_tr, a2, mean velocity, P"));
      }
      else
        warn_if_set(scene,
                    {"Accuracy", "Target quantities"},
                    "Accuracy/Target relative error = 0 (off)");
    }

    nlohmann::json
    to_json(const QuantityErrors &e)
    {
      return {{"T_tr", e.T_tr},
              {"a2", e.a2},
              {"mean_velocity", e.mean_velocity},
              {"P_L1", e.P_L1}};
    }

    nlohmann::json
    to_json(const ErrorPart &p)
    {
      if (!p.estimated)
        return nullptr;
      return {{"method", p.method},
              {"error", to_json(p.error)},
              {"difference", to_json(p.difference)},
              {"factor", p.factor},
              {"n_dofs", p.n_dofs},
              {"cost_time_s", p.cost_s}};
    }

    void
    add_estimate(nlohmann::json &summary, const ErrorEstimate *estimate)
    {
      const auto total = estimate ? estimate->total() : QuantityErrors{};
      const auto value = [&](const double x)
      { return estimate ? nlohmann::json(x) : nlohmann::json(nullptr); };
      summary["T_tr_error"]          = value(total.T_tr);
      summary["a2_error"]            = value(total.a2);
      summary["mean_velocity_error"] = value(total.mean_velocity);
      summary["P_L1_error"]          = value(total.P_L1);
      if (!estimate)
      {
        summary["error_estimate"] = nullptr;
        return;
      }
      summary["error_estimate"] = {{"space", to_json(estimate->space)},
                                   {"time", to_json(estimate->time)},
                                   {"relaxed", estimate->relaxed},
                                   {"cost_time_s", estimate->cost_s()}};
    }

    nlohmann::json
    to_json(const AccuracyLevel &l)
    {
      return {{"cells_per_thermal_speed", l.resolution.cells_per_thermal_speed},
              {"degree", l.resolution.degree},
              {"relative_tolerance", l.resolution.relative_tolerance},
              {"absolute_tolerance", l.resolution.absolute_tolerance},
              {"n_dofs", l.n_dofs},
              {"relative_error", to_json(l.relative)},
              {"wall_time_s", l.wall_s}};
    }

    /// The summary's mesh_stages block of a staged run.
    template <int dim>
    nlohmann::json
    mesh_stages_json(const SceneSolution<dim> &s)
    {
      double         max_transfer_error = 0, max_mass_defect = 0;
      nlohmann::json stages = nlohmann::json::array();
      for (const auto &st : s.stages)
      {
        max_transfer_error = std::max(max_transfer_error, st.transfer_error);
        max_mass_defect = std::max(max_mass_defect, std::abs(st.transfer_mass_defect));
        stages.push_back(to_json(st));
      }
      const StagedExtremes &e = s.evolution.extremes;
      return {{"count", s.stages.size()},
              {"max_transfer_error", max_transfer_error},
              {"max_transfer_mass_defect", max_mass_defect},
              // over all output times, for the invariants of the whole run
              {"max_L2_exact_relative",
               s.problem->has_exact_transient() ? nlohmann::json(e.max_exact)
                                                : nlohmann::json()},
              {"min_P_over_max_P", e.min_ratio},
              {"initial_min_P_over_max_P", e.initial_ratio},
              {"stages", stages}};
    }

    /// The summary's target block of a target accuracy.
    template <int dim>
    nlohmann::json
    target_json(const AccuracySettings &accuracy, const SceneSolution<dim> &s)
    {
      nlohmann::json levels = nlohmann::json::array();
      for (const auto &l : s.levels)
        levels.push_back(to_json(l));
      std::vector<std::string> quantities;
      for (const auto q : accuracy.quantities)
        quantities.push_back(target_quantity_key(q));
      return {{"relative_error", accuracy.target},
              {"quantities", quantities},
              {"levels", levels},
              {"dof_budget", accuracy.dof_budget},
              {"reached", s.estimate != nullptr}};
    }

    /// Why a run has no error estimate (its second solve failed).
    std::string
    estimate_missing(const std::exception_ptr &failure)
    {
      try
      {
        std::rethrow_exception(failure);
      }
      catch (const Interrupted &e)
      {
        return "no error estimate: " + std::string(e.what()) +
               "; the results are the run's own";
      }
      catch (const std::exception &e)
      {
        return "no error estimate: its second solve failed (" + user_message(e) +
               "); the results are the run's own";
      }
      return "no error estimate: its second solve failed";
    }

    /// The run's closing lines: T_tr and a2 with their estimates, and the
    /// resolution a target accuracy reached.
    template <int dim>
    void
    print_result(const RunRecord          &record,
                 const Scene              &scene,
                 const AccuracySettings   &accuracy,
                 const SceneSolution<dim> &s,
                 const bool                stationary,
                 const double              wall)
    {
      const Diagnostics   &last     = s.last;
      const ErrorEstimate *estimate = s.estimate.get();
      std::cout << std::setprecision(10) << "granbath: T_tr = " << last.T_tr;
      if (estimate)
        std::cout << std::setprecision(2) << " +- " << estimate->total().T_tr
                  << " (discretisation)";
      std::cout << std::setprecision(10) << " (Langevin theory "
                << scene.reference_theory().T_tr << "), a2 = " << last.a2;
      if (estimate)
        std::cout << std::setprecision(2) << " +- " << estimate->total().a2;
      if (estimate)
      {
        std::cout << ", |<V>| error " << estimate->total().mean_velocity
                  << ", P L1 error " << estimate->total().P_L1 << " (T_tr: space "
                  << estimate->space.error.T_tr;
        if (estimate->time.estimated)
          std::cout << ", time " << estimate->time.error.T_tr;
        std::cout << "; estimate " << std::setprecision(3) << estimate->cost_s()
                  << " s)";
      }
      std::cout << std::setprecision(10) << ", mass = " << last.mass << ", "
                << s.problem->n_dofs() << " dofs, " << std::setprecision(3) << wall
                << " s; results in " << record.place() << "\n";
      if (accuracy.targeted() && estimate)
        std::cout << std::setprecision(3) << "granbath: target relative error "
                  << accuracy.target << " reached in " << s.levels.size()
                  << " level(s): Cells per thermal speed "
                  << s.settings.mesh.cells_per_thermal_speed << ", degree "
                  << s.settings.degree
                  << tolerance_text(stationary, s.settings.time.relative_tolerance)
                  << ", " << s.problem->n_dofs() << " dofs\n";
    }

    /// The solution into the record: the checks' warnings, the summary, the
    /// timeseries and the plot; then the closing lines.
    template <int dim>
    nlohmann::json
    write_solution(RunRecord                 &record,
                   const Scene               &scene,
                   const AccuracySettings    &accuracy,
                   const SceneSolution<dim>  &s,
                   const RecordObserver<dim> &observer,
                   const bool                 stationary)
    {
      check_domain(record, s.settings, *s.problem, s.last);
      check_resolution(record, s.settings, s.last);
      check_initial_projection(record, s.settings, s);
      auto &summary = record.summary();
      add_results(summary, s, observer.snapshots);
      add_estimate(summary, s.estimate.get());
      summary["error_estimate_missing"] =
          s.estimate_failure ? nlohmann::json(estimate_missing(s.estimate_failure))
                             : nlohmann::json();
      summary["mesh_stages"] = s.staged ? mesh_stages_json(s) : nlohmann::json();
      if (accuracy.targeted())
        summary["target"] = target_json(accuracy, s);
      record.add_file("timeseries.csv", observer.timeseries);
      add_plot(record, *s.problem, s.final_state, s.last, stationary, s.staged);
      const double wall   = record.elapsed_seconds();
      const auto   result = record.finish();
      if (record.talk())
        print_result(record, scene, accuracy, s, stationary, wall);
      return result;
    }

    template <int dim>
    nlohmann::json
    solve_and_record(const Scene &scene, RunRecord &record, const bool stationary)
    {
      const auto accuracy = AccuracySettings::parse_parameters(scene.parameters);
      // A checkpoint says which accuracy level it is of; --resume continues
      // the first level only (the later levels' resolutions come from the
      // estimates of the earlier ones, which the checkpoint does not hold).
      const auto &r = record.resumed_state();
      if (!r.is_null() && r.value("accuracy_level", 0u) != 0)
        AssertThrow(
            false,
            dealii::ExcMessage("--resume " + record.directory() +
                               ": the run was interrupted at accuracy level " +
                               std::to_string(r.value("accuracy_level", 0u) + 1) +
                               " of Accuracy/Target relative error; --resume continues "
                               "the first level only: run the scene afresh"));
      const bool     resuming = !stationary && !r.is_null();
      EvolutionState resumed;
      if (resuming)
        resumed = evolution_state_from(r);
      FeSettings settings = scene;
      settings.progress   = record.progress();
      RecordObserver<dim>      observer(record, scene, stationary, accuracy.target);
      const SceneSolution<dim> s =
          solve_scene(settings,
                      stationary ? SolveKind::stationary : SolveKind::evolve,
                      accuracy,
                      resuming ? &resumed : nullptr,
                      observer);
      // Interrupted during the estimate, the run is not finished: the
      // interruption's one line says what is complete and how to resume.
      if (s.estimate_failure && !s.interrupted)
        record.warn(estimate_missing(s.estimate_failure));
      if (s.interrupted)
      {
        // What is complete: the state and the timeseries at the last output
        // time (t_end in the summary says which). Interrupted during the
        // error estimate, the checkpoint holds every output time, and
        // --resume integrates nothing and estimates again.
        add_results(record.summary(), s, observer.snapshots);
        record.add_file("timeseries.csv", observer.timeseries);
        record.finish_interrupted(
            evolve_state(s.evolution, observer.timeseries, observer.snapshots));
      }
      return write_solution(record, scene, accuracy, s, observer, stationary);
    }

    /// A SIGINT/SIGTERM is polled in every task (docs/stability.md,
    /// "Interruption and resume"). An evolve stops at its last output time
    /// (solve_and_record handles it). Where nothing is complete yet (the
    /// jump-kernel assembly, a stationary solve, which has no partial answer)
    /// an Interrupted arrives here: summary.json says "complete": false, the
    /// checkpoint holds no state, and --resume runs the scene afresh.
    nlohmann::json
    run(const Scene &scene, const RunOptions &options, const bool stationary)
    {
      install_interrupt_handlers();
      RunRecord record(scene, options);
      try
      {
        return scene.physics.dimension == 3
                   ? solve_and_record<3>(scene, record, stationary)
                   : solve_and_record<2>(scene, record, stationary);
      }
      catch (const Interrupted &e)
      {
        record.summary()["interrupted_during"] = e.during;
        record.finish_interrupted(nlohmann::json());
      }
    }
  } // namespace

  namespace
  {
    /// The numeric summary keys of the FE tasks (TaskEntry::quantities).
    std::vector<std::string>
    fe_quantities()
    {
      auto patterns = scene_block_quantities();
      patterns.insert(
          patterns.end(),
          {"T_tr",
           "a2",
           "mass",
           "mass_drift",
           "min_P",
           "max_P",
           "negative_mass",
           "mean_velocity/*",
           // The discretisation error estimates (solver/accuracy.h) and the target
           // accuracy's levels.
           "T_tr_error",
           "a2_error",
           "mean_velocity_error",
           "P_L1_error",
           "error_estimate/*",
           "error_estimate/*/*",
           "error_estimate/*/*/*",
           "target/*",
           "target/levels/*",
           "target/levels/*/*",
           "target/levels/*/*/*",
           // Mesh/Adapt in time: the stage meshes (solver/adaptive_evolution.h).
           "mesh_stages/*",
           "mesh_stages/stages/*/*",
           "mesh_stages/stages/*/*/*",
           // Evolve on one mesh: the initial condition's projection
           // (solver/positive_projection.h).
           "initial_projection/*",
           "energy_balance",
           "energy_balance_relative",
           "L1_stationary",
           "L2_stationary",
           "L1_exact",
           "L2_exact",
           "L2_exact_relative",
           "t_end",
           "n_dofs",
           "n_cells",
           "degree",
           "domain_half_width",
           "assembly_time_s",
           "matrix_entries",
           "matrix_entries_pruned",
           "memory_estimate_bytes",
           "coefficient_time_s",
           "stationary_solve_time_s",
           "stationary_iterations",
           "boundary_probability",
           "boundary_fourth_moment_share",
           "time_integration/steps",
           "time_integration/order",
           "time_integration/rhs_evaluations",
           "time_integration/linear_solves",
           "time_integration/factorizations",
           "time_integration/krylov_iterations",
           "time_integration/mass_solves",
           "time_integration/wall_time_s",
           "time_integration/factorization_time_s",
           "time_integration/linear_solve_time_s",
           "time_integration/mass_solve_time_s",
           "units/velocity",
           "units/time",
           "units/T_ref",
           "wall_time_s"});
      return patterns;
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
    // Subsection Accuracy, read by evolve and stationary (declared once).
    t.declare_parameters = AccuracySettings::declare_parameters;
    t.validate           = [](Scene &s)
    {
      validate_accuracy(s);
      warn_if_set(s, {"Monte Carlo"}, "Task = evolve runs no Monte Carlo");
      if (s.mesh.adapt_in_time == MeshSettings::AdaptInTime::on)
      {
        AssertThrow(s.initial.type == InitialConditionSettings::Type::gaussian,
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
      if (s.initial.type == InitialConditionSettings::Type::gaussian)
        for (const auto *name : {"Function expression", "Function constants"})
          warn_if_set(s, {"Initial condition", name}, "Type = gaussian");
    };
    t.dimensions = {2, 3};
    t.run        = [](const Scene &s, const RunOptions &o) { return run(s, o, false); };
    t.quantities = fe_quantities;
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
      validate_accuracy(s);
      warn_if_set(s, {"Monte Carlo"}, "Task = stationary runs no Monte Carlo");
      warn_if_set(s, {"Time stepping"}, "Task = stationary does no time stepping");
      warn_if_set(
          s, {"Initial condition"}, "Task = stationary needs no initial condition");
    };
    t.dimensions = {2, 3};
    t.run        = [](const Scene &s, const RunOptions &o) { return run(s, o, true); };
    t.quantities = fe_quantities;
    return t;
  }
} // namespace granbath::tasks
