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
#include <solver/time_integrator.h>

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
      s << std::setprecision(17) << x;
      return s.str();
    }

    std::string
    csv_row(const Diagnostics &d, const double t_scaled)
    {
      // 17 digits: every double round-trips (the interrupted run's t_end in
      // summary.json equals the last row's t).
      std::ostringstream s;
      s << std::setprecision(17) << d.t << ',' << t_scaled << ',' << d.mass << ','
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

    /// What the run computed, for the summary.
    struct Outcome
    {
      Diagnostics               last{};
      TimeIntegrationStatistics stats;
      double                    max_mass_drift = 0;
      double                    solve_seconds  = 0;
      std::string               timeseries     = csv_header();
      std::vector<std::string>  snapshots;
      dealii::Vector<double>    final_state; ///< the state at the end
      /// Evolve: the state at the last output time and what continues from
      /// it (docs/stability.md, "Interruption and resume").
      double                 t            = 0;
      unsigned int           n_observed   = 0; ///< output times done, t0 included
      double                 initial_mass = 0;
      dealii::Vector<double> y;
      bool                   interrupted = false;
      /// A staged evolution's part of the checkpoint (null on one mesh).
      nlohmann::json staged;
      /// Evolve on one mesh: what the projection of the initial condition did
      /// (solver/positive_projection.h) and T_tr of the projection at t = 0.
      std::optional<PositiveProjectionReport> initial_projection;
      double                                  initial_T_tr = 0;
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

    /// The evolve checkpoint: everything at the last output time (JSON
    /// doubles round-trip exactly).
    nlohmann::json
    plain_evolve_state(const Outcome &o)
    {
      return {{"t", o.t},
              {"n_observed", o.n_observed},
              {"initial_mass", o.initial_mass},
              {"max_mass_drift", o.max_mass_drift},
              {"statistics", statistics_json(o.stats)},
              {"timeseries", o.timeseries},
              {"snapshots", o.snapshots},
              {"y", std::vector<double>(o.y.begin(), o.y.end())}};
    }

    /// The evolve checkpoint: on one mesh, or ("staged") on stage meshes.
    nlohmann::json
    evolve_state(const Outcome &o)
    {
      auto state = plain_evolve_state(o);
      if (!o.staged.is_null())
        state["staged"] = o.staged;
      return state;
    }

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
                << " thermal speeds, unknown " << problem.unknown_description() << ", "
                << problem.n_matrix_entries() << " matrix entries, assembly "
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
      const auto      h = [&]
      {
        const Heartbeat progress(record.progress(),
                                 "stationary solve, " +
                                     std::to_string(problem.n_dofs()) + " dofs");
        return problem.stationary_solution();
      }();
      stop_if_interrupted("the stationary solve");
      outcome.solve_seconds = stopwatch.seconds();
      outcome.last          = problem.diagnostics(h, 0.0);
      outcome.last.t        = std::numeric_limits<double>::infinity();
      outcome.timeseries +=
          csv_row(outcome.last, std::numeric_limits<double>::infinity());
      snapshot(record, scene, problem, h, outcome);
      outcome.final_state = h;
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

    /// Evolve from the initial condition, or from the checkpoint of an
    /// interrupted run (--resume): the integrator restarts at output times
    /// (solver/time_integrator.h), so the continued run takes the same steps.
    /// A checkpoint is written at an output time when one is due; on an
    /// interruption the outcome is the state at the last output time.
    Outcome
    evolve_in_time(RunRecord                 &record,
                   const Scene               &scene,
                   const FokkerPlanckProblem &problem,
                   const bool                 may_resume)
    {
      Outcome outcome;
      auto    h                  = problem.initial_condition();
      outcome.initial_projection = problem.initial_projection_report();
      outcome.initial_T_tr       = problem.diagnostics(h, 0.0).T_tr;
      if (const auto &p = *outcome.initial_projection; p.limited && record.talk())
        std::cout << std::setprecision(3)
                  << "  initial condition: projection limited to P >= 0 (min P was "
                  << p.min_P_over_max_P_before
                  << " of max P; mass kept), T_tr(0) = " << outcome.initial_T_tr
                  << " against the initial density's " << p.T_tr_function << "\n";
      auto             times = output_times(scene.time);
      IntegrationStart start;
      if (const auto &r = record.resumed_state(); may_resume && !r.is_null())
      {
        outcome.t              = r.at("t");
        outcome.n_observed     = r.at("n_observed");
        outcome.initial_mass   = r.at("initial_mass");
        outcome.max_mass_drift = r.at("max_mass_drift");
        outcome.stats          = statistics_from_json(r.at("statistics"));
        outcome.timeseries     = r.at("timeseries").get<std::string>();
        outcome.snapshots      = r.at("snapshots").get<std::vector<std::string>>();
        const auto y           = r.at("y").get<std::vector<double>>();
        AssertThrow(y.size() == h.size() && outcome.n_observed >= 1 &&
                        outcome.n_observed - 1 <= times.size(),
                    dealii::ExcMessage("the checkpoint does not fit this scene's "
                                       "mesh; run the scene afresh"));
        std::copy(y.begin(), y.end(), h.begin());
        times.erase(times.begin(), times.begin() + (outcome.n_observed - 1));
        outcome.last        = problem.diagnostics(h, outcome.t);
        outcome.y           = h;
        start.statistics    = outcome.stats;
        start.observe_start = false;
      }
      Progress   progress(record.progress(), scene.time.end_time);
      const auto stats = integrate_linear_system(
          problem.mass_matrix(),
          problem.discrete_operator(),
          problem.time_settings(scene.time),
          problem.dof_weights(),
          outcome.t,
          times,
          h,
          [&](const double                     t,
              const dealii::Vector<double>    &y,
              const TimeIntegrationStatistics &s)
          {
            outcome.last = problem.diagnostics(y, t);
            if (outcome.n_observed++ == 0)
              outcome.initial_mass = outcome.last.mass;
            outcome.max_mass_drift =
                std::max(outcome.max_mass_drift,
                         std::abs(outcome.last.mass - outcome.initial_mass) /
                             outcome.initial_mass);
            outcome.timeseries += csv_row(outcome.last, t);
            snapshot(record, scene, problem, y, outcome);
            outcome.t     = t;
            outcome.y     = y;
            outcome.stats = s;
            if (record.checkpoint_due())
              record.checkpoint(evolve_state(outcome));
            progress.update(t, s.n_steps);
          },
          start);
      outcome.final_state = h;
      outcome.interrupted = stats.interrupted;
      if (!stats.interrupted)
        outcome.stats = stats;
      else // the counts at the last output time, as the checkpoint has them
        outcome.stats.wall_time_s = stats.wall_time_s;
      return outcome;
    }

    nlohmann::json
    to_json(const EvolutionStage &st)
    {
      return {{"t_start", st.t_start},
              {"t_end", st.t_end},
              {"n_dofs", st.n_dofs},
              {"n_cells", st.n_cells},
              {"degree", st.degree},
              {"start_mean", {st.start[0], st.start[1]}},
              {"start_width", st.start[2]},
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
      st.t_start              = j.at("t_start");
      st.t_end                = j.at("t_end");
      st.n_dofs               = j.at("n_dofs");
      st.n_cells              = j.at("n_cells");
      st.degree               = j.value("degree", 0u);
      st.start                = {{j.at("start_mean")[0],
                                  j.at("start_mean")[1],
                                  j.at("start_width").get<double>()}};
      st.transfer_error       = j.at("transfer_error");
      st.transfer_mass_defect = j.at("transfer_mass_defect");
      st.assembly_time_s      = j.at("assembly_time_s");
      st.n_steps              = j.at("steps");
      st.from                 = j.at("design_from");
      st.to                   = j.at("design_to");
      st.weight               = parse_weight_choice(j.value("weight", std::string()));
      return st;
    }

    /// The running extremes a staged run reports over all output times.
    struct StagedExtremes
    {
      double max_exact = 0, min_ratio = 1, initial_ratio = 1;
    };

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

    /// Evolution on stage meshes that follow the distribution
    /// (solver/adaptive_evolution.h), from the initial condition or from the
    /// checkpoint of an interrupted staged run (\p may_resume: the first
    /// level); \p problem becomes the stage of the last output time, \p
    /// evolution what the error estimate replays, \p stages the summary's
    /// mesh_stages block.
    Outcome
    evolve_in_stages(RunRecord                                  &record,
                     const Scene                                &scene,
                     const bool                                  may_resume,
                     std::shared_ptr<const FokkerPlanckProblem> &problem,
                     AdaptiveEvolution                          &evolution,
                     nlohmann::json                             &stages)
    {
      Outcome                outcome;
      StagedExtremes         extremes;
      StagedState            resume;
      dealii::Vector<double> resume_y;
      StagedStart            start;
      if (const auto &r = record.resumed_state(); may_resume && !r.is_null())
      {
        AssertThrow(r.contains("staged"),
                    dealii::ExcMessage("the checkpoint is of a run on one mesh, and "
                                       "this scene evolves on stage meshes "
                                       "(Mesh/Adapt in time); run the scene afresh"));
        outcome.t              = r.at("t");
        outcome.n_observed     = r.at("n_observed");
        outcome.initial_mass   = r.at("initial_mass");
        outcome.max_mass_drift = r.at("max_mass_drift");
        outcome.stats          = statistics_from_json(r.at("statistics"));
        outcome.timeseries     = r.at("timeseries").get<std::string>();
        outcome.snapshots      = r.at("snapshots").get<std::vector<std::string>>();
        const auto &j          = r.at("staged");
        resume.t               = j.at("t");
        for (const auto &st : j.at("stages"))
          resume.stages.push_back(stage_from_json(st));
        resume.completed       = statistics_from_json(j.at("completed"));
        resume.stage           = statistics_from_json(j.at("stage"));
        extremes.max_exact     = j.at("max_L2_exact_relative");
        extremes.min_ratio     = j.at("min_P_over_max_P");
        extremes.initial_ratio = j.at("initial_min_P_over_max_P");
        const auto y           = r.at("y").get<std::vector<double>>();
        resume_y.reinit(y.size());
        std::copy(y.begin(), y.end(), resume_y.begin());
        outcome.y      = resume_y;
        outcome.staged = j;
        start.resume   = &resume;
        start.resume_y = &resume_y;
      }
      const unsigned int n_observed_before = outcome.n_observed;
      Progress           progress(record.progress(), scene.time.end_time);
      evolution = evolve_adaptively(
          scene,
          AdaptiveEvolutionSettings{},
          output_times(scene.time),
          [&](const FokkerPlanckProblem       &stage,
              const double                     t,
              const dealii::Vector<double>    &y,
              const TimeIntegrationStatistics &s,
              const StagedState               &where)
          {
            outcome.last = stage.diagnostics(y, t);
            if (outcome.n_observed++ == 0)
              outcome.initial_mass = outcome.last.mass;
            outcome.max_mass_drift =
                std::max(outcome.max_mass_drift,
                         std::abs(outcome.last.mass - outcome.initial_mass) /
                             outcome.initial_mass);
            outcome.timeseries += csv_row(outcome.last, t);
            if (!std::isnan(outcome.last.L2_exact_relative))
              extremes.max_exact =
                  std::max(extremes.max_exact, outcome.last.L2_exact_relative);
            // t = 0 is the projection of the initial condition, the same on
            // a static mesh; t > 0 is what the evolution did.
            double &ratio = t == 0 ? extremes.initial_ratio : extremes.min_ratio;
            ratio         = std::min(ratio, outcome.last.min_P / outcome.last.max_P);
            snapshot(record, scene, stage, y, outcome);
            outcome.t      = t;
            outcome.y      = y;
            outcome.stats  = s;
            outcome.staged = staged_json(where, extremes);
            if (record.checkpoint_due())
              record.checkpoint(evolve_state(outcome));
            progress.update(t, s.n_steps);
          },
          start);
      problem = evolution.problem;
      // Resumed where nothing was left to observe (e.g. in the error
      // estimate): the state at the checkpoint's output time.
      if (outcome.n_observed == n_observed_before)
        outcome.last = problem->diagnostics(outcome.y, outcome.t);
      if (evolution.interrupted)
      {
        outcome.interrupted = true;
        return outcome;
      }
      outcome.stats             = evolution.stats;
      outcome.final_state       = evolution.state;
      double max_transfer_error = 0, max_mass_defect = 0;
      stages = nlohmann::json::array();
      for (const auto &st : evolution.stages)
      {
        max_transfer_error = std::max(max_transfer_error, st.transfer_error);
        max_mass_defect = std::max(max_mass_defect, std::abs(st.transfer_mass_defect));
        stages.push_back(to_json(st));
      }
      stages = {{"count", evolution.stages.size()},
                {"max_transfer_error", max_transfer_error},
                {"max_transfer_mass_defect", max_mass_defect},
                // over all output times, for the invariants of the whole run
                {"max_L2_exact_relative",
                 problem->has_exact_transient() ? nlohmann::json(extremes.max_exact)
                                                : nlohmann::json()},
                {"min_P_over_max_P", extremes.min_ratio},
                {"initial_min_P_over_max_P", extremes.initial_ratio},
                {"stages", stages}};
      if (record.talk())
        std::cout << "  mesh followed the distribution in " << evolution.stages.size()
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

    /// The initial condition on the mesh: a step in a function start (or a
    /// Gaussian narrower than the cells) is not resolved, and the limited
    /// projection (P >= 0, mass kept) moves its moments by about the cut
    /// cells' share (docs/stability.md, "A discontinuous start"). Above 1e-3
    /// of T_tr: a warning with the numbers and the fix.
    void
    check_initial_projection(RunRecord     &record,
                             const Scene   &scene,
                             const Outcome &outcome)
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

    void
    add_results(nlohmann::json            &summary,
                const Scene               &scene,
                const FokkerPlanckProblem &problem,
                const Outcome             &outcome)
    {
      const Diagnostics &last                 = outcome.last;
      const auto        &units                = problem.units();
      const auto         time                 = problem.time_settings(scene.time);
      summary["effects"]                      = problem.effect_names();
      summary["T_tr"]                         = last.T_tr;
      summary["mass"]                         = last.mass;
      summary["mass_drift"]                   = outcome.max_mass_drift;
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
      summary["boundary_probability"]         = last.boundary_probability;
      summary["boundary_fourth_moment_share"] = last.boundary_fourth_moment_share;
      nlohmann::json work                     = work_json(outcome.stats);
      work["method"]                          = time.method;
      work["order"]                           = time.order;
      work["step_controller"]                 = time.step_controller;
      work["preconditioner"]                  = time.preconditioner;
      summary["time_integration"]             = work;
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
      summary["snapshots"] = outcome.snapshots;
    }

    /// P_slice.csv (evolve: with the initial condition; stationary: with
    /// P_map.csv and P_radial.csv about the run's mean velocity) and the
    /// run's PNG drawn from them (docs/plots.md).
    void
    add_plot(RunRecord                    &record,
             const FokkerPlanckProblem    &problem,
             const dealii::Vector<double> &h,
             const Diagnostics            &last,
             const bool                    stationary,
             const bool                    staged)
    {
      const DensitySlice slice = problem.density_slice(h);
      if (stationary)
      {
        record.add_file("P_slice.csv", density_slice_csv(slice));
        // The core: 5 thermal speeds of the run's T_tr around its mean for
        // the map (65 x 65 points, about 200 KB), 8 for the radial profile
        // (161 radii, 128 angles: the trapezoid rule's angular mean is exact
        // for the Fourier modes of order below 128).
        const DensityEvaluator P(problem, h);
        const double           M = problem.units().M, v_run = std::sqrt(last.T_tr / M);
        record.add_file(
            "P_map.csv",
            density_map_csv(density_map(P, last.mean_velocity, 5 * v_run, 65)));
        record.add_file("P_radial.csv",
                        radial_profile_csv(radial_profile(P,
                                                          last.mean_velocity,
                                                          8 * v_run,
                                                          161,
                                                          128,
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

    /// Subsection Accuracy (docs/accuracy.md): error estimates and the
    /// target accuracy.
    struct AccuracyOptions
    {
      std::string              estimate = "auto"; ///< auto | on | off
      double                   target   = 0;      ///< relative error; 0 = off
      std::vector<std::string> quantities{"T_tr"};
      double                   dof_budget = 1e6;
      unsigned int             max_levels = 6;
    };

    void
    declare_accuracy(dealii::ParameterHandler &prm)
    {
      using namespace dealii::Patterns;
      prm.enter_subsection("Accuracy");
      {
        prm.declare_entry(
            "Error estimate",
            "auto",
            Selection("auto|on|off"),
            "Task = stationary and evolve: estimate the discretisation error of "
            "T_tr, a2, the mean velocity and P (L1), in space (a second solve "
            "one Element degree higher on the same mesh) and in time (evolve: "
            "a second integration with both tolerances 100 times tighter); "
            "summary.json *_error keys and the error_estimate block. 'auto' = "
            "on, except for a jump kernel (boltzmann), whose assembly one "
            "degree higher costs about twice the run's (tens of s at large "
            "M): set 'on' there, or a target accuracy, to have it.");
        prm.declare_entry(
            "Target relative error",
            "0",
            Double(0),
            "0 = off. Otherwise refine (cells per thermal speed, element "
            "degree, time tolerances) until the estimated relative error of "
            "each of 'Target quantities' is below this value: T_tr_error/T_tr, "
            "a2_error, mean_velocity_error/sqrt(T_tr/M), P_L1_error.");
        prm.declare_entry("Target quantities",
                          "T_tr",
                          MultipleSelection("T_tr|a2|mean velocity|P"),
                          "The quantities whose estimate must meet 'Target "
                          "relative error' (P: its L1 error).");
        prm.declare_entry(
            "Dof budget",
            "1000000",
            Double(100),
            "The target accuracy stops with an error (exit status 1, nothing "
            "written) instead of solving a level with more degrees of freedom "
            "than this (predicted from the level before; the memory of the "
            "direct solver grows with it).");
        prm.declare_entry("Maximum levels",
                          "6",
                          Integer(1, 20),
                          "The target accuracy stops with an error (exit status 1, "
                          "nothing written) after this many solves without reaching "
                          "the target.");
      }
      prm.leave_subsection();
    }

    AccuracyOptions
    parse_accuracy(const Scene &scene)
    {
      AccuracyOptions a;
      if (scene.parameters == nullptr)
        return a;
      auto &prm = *scene.parameters;
      prm.enter_subsection("Accuracy");
      a.estimate   = prm.get("Error estimate");
      a.target     = prm.get_double("Target relative error");
      a.dof_budget = prm.get_double("Dof budget");
      a.max_levels = prm.get_integer("Maximum levels");
      a.quantities.clear();
      for (const auto &q :
           dealii::Utilities::split_string_list(prm.get("Target quantities")))
        a.quantities.push_back(q == "mean velocity" ? "mean_velocity"
                               : q == "P"           ? "P_L1"
                                                    : q);
      prm.leave_subsection();
      return a;
    }

    void
    validate_accuracy(Scene &scene)
    {
      const auto a = parse_accuracy(scene);
      if (a.target > 0)
      {
        AssertThrow(a.estimate != "off",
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

    double
    get(const QuantityErrors &e, const std::string &quantity)
    {
      return quantity == "T_tr"            ? e.T_tr
             : quantity == "a2"            ? e.a2
             : quantity == "mean_velocity" ? e.mean_velocity
                                           : e.P_L1;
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
                                   {"cost_time_s", estimate->cost_s()}};
    }

    /// One rung of the target accuracy's ladder.
    struct Level
    {
      Resolution     resolution;
      unsigned int   n_dofs;
      QuantityErrors relative;
      double         wall_s;
    };

    nlohmann::json
    to_json(const Level &l)
    {
      return {{"cells_per_thermal_speed", l.resolution.cells_per_thermal_speed},
              {"degree", l.resolution.degree},
              {"relative_tolerance", l.resolution.relative_tolerance},
              {"absolute_tolerance", l.resolution.absolute_tolerance},
              {"n_dofs", l.n_dofs},
              {"relative_error", to_json(l.relative)},
              {"wall_time_s", l.wall_s}};
    }

    Resolution
    resolution_of(const Scene &s)
    {
      return {s.mesh.cells_per_thermal_speed,
              s.degree,
              s.time.relative_tolerance,
              s.time.absolute_tolerance};
    }

    void
    apply(const Resolution &r, Scene &s)
    {
      s.mesh.cells_per_thermal_speed = r.cells_per_thermal_speed;
      s.degree                       = r.degree;
      s.time.relative_tolerance      = r.relative_tolerance;
      s.time.absolute_tolerance      = r.absolute_tolerance;
    }

    /// Degrees of freedom of \p r predicted from the level just solved: the
    /// dofs per axis scale with cells times degree.
    double
    predicted_dofs(const Resolution  &now,
                   const unsigned int n_dofs,
                   const Resolution  &r)
    {
      const double per_axis = (r.cells_per_thermal_speed * r.degree) /
                              (now.cells_per_thermal_speed * now.degree);
      return n_dofs * per_axis * per_axis;
    }

    /// The run's error estimate by second solves (a staged run's replay its
    /// stage meshes). The run itself is complete here: a second solve that
    /// fails costs the estimate, never the results; \p missing and a warning
    /// then say why, and the estimate is null.
    std::unique_ptr<ErrorEstimate>
    try_estimate(RunRecord                 &record,
                 const Scene               &fe_scene,
                 const FokkerPlanckProblem &problem,
                 const Outcome             &outcome,
                 const AdaptiveEvolution   *evolution,
                 const bool                 stationary,
                 const std::vector<double> &times,
                 std::string               &missing)
    {
      try
      {
        return std::make_unique<ErrorEstimate>(
            evolution != nullptr
                ? estimate_staged_errors(fe_scene, *evolution, outcome.last, times)
                : estimate_errors(fe_scene,
                                  problem,
                                  outcome.final_state,
                                  outcome.last,
                                  stationary,
                                  times,
                                  {true, true}));
      }
      catch (const RunInterrupted &)
      {
        throw;
      }
      catch (const std::exception &e)
      {
        missing = "no error estimate: its second solve failed (" + user_message(e) +
                  "); the results are the run's own";
        record.warn(missing);
      }
      return nullptr;
    }

    /// The run's closing lines: T_tr and a2 with their estimates, and the
    /// resolution a target accuracy reached (\p levels, if targeted).
    void
    print_result(const RunRecord                          &record,
                 const Scene                              &scene,
                 const Scene                              &fe_scene,
                 const FokkerPlanckProblem                &problem,
                 const Diagnostics                        &last,
                 const ErrorEstimate                      *estimate,
                 const std::vector<Level>                 *levels,
                 const double                              target,
                 const double                              wall,
                 const std::function<std::string(double)> &tolerance_text)
    {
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
                << problem.n_dofs() << " dofs, " << std::setprecision(3) << wall
                << " s; results in " << record.directory() << "\n";
      if (levels != nullptr && estimate)
        std::cout << std::setprecision(3) << "granbath: target relative error "
                  << target << " reached in " << levels->size()
                  << " level(s): Cells per thermal speed "
                  << fe_scene.mesh.cells_per_thermal_speed << ", degree "
                  << fe_scene.degree << tolerance_text(fe_scene.time.relative_tolerance)
                  << ", " << problem.n_dofs() << " dofs\n";
    }

    nlohmann::json
    run_levels(const Scene &scene, RunRecord &record, const bool stationary)
    {
      const AccuracyOptions accuracy = parse_accuracy(scene);
      const bool            targeted = accuracy.target > 0;
      Scene                 fe_scene = scene; // this level's resolution
      fe_scene.progress              = record.progress();
      std::shared_ptr<const FokkerPlanckProblem> problem;
      Outcome                                    outcome;
      std::unique_ptr<ErrorEstimate>             estimate;
      std::string                                estimate_missing; ///< why, if so
      std::vector<Level>                         levels;
      const std::vector<double>                  times = output_times(scene.time);
      // Below about 100 roundoffs ARKODE refuses the tolerance (app/scene.cc).
      constexpr double min_rtol = 1e-13;
      // The largest Discretization/Element degree a scene accepts.
      constexpr unsigned int max_degree     = 6;
      const auto             tolerance_text = [stationary](const double rtol)
      {
        std::ostringstream t;
        if (!stationary)
          t << std::setprecision(3) << ", Relative tolerance " << rtol;
        return t.str();
      };
      // Mesh/Adapt in time: stage meshes that follow the distribution; the
      // summary then describes the last stage's mesh and lists the stages.
      const bool staged =
          !stationary &&
          (scene.mesh.adapt_in_time == "true" ||
           (scene.mesh.adapt_in_time == "auto" && far_from_stationary(fe_scene)));
      nlohmann::json    stages;
      AdaptiveEvolution evolution;
      // A checkpoint says which accuracy level it is of; --resume continues
      // the first level only (the later levels' resolutions come from the
      // estimates of the earlier ones, which the checkpoint does not hold).
      if (const auto &r = record.resumed_state();
          !r.is_null() && r.value("accuracy_level", 0u) != 0)
        AssertThrow(
            false,
            dealii::ExcMessage("--resume " + record.directory() +
                               ": the run was interrupted at accuracy level " +
                               std::to_string(r.value("accuracy_level", 0u) + 1) +
                               " of Accuracy/Target relative error; --resume continues "
                               "the first level only: run the scene afresh"));
      for (unsigned int level = 0;; ++level)
      {
        const Stopwatch level_watch;
        record.set_checkpoint_context({{"accuracy_level", level}});
        const bool will_estimate = accuracy.estimate == "on" || targeted ||
                                   (accuracy.estimate == "auto" &&
                                    !scene_effect_properties(fe_scene).has_jump_kernel);
        fe_scene.estimate_degree = will_estimate ? fe_scene.degree + 1 : 0;
        if (staged)
        {
          if (level == 0)
            record.banner();
          outcome = evolve_in_stages(
              record, fe_scene, level == 0, problem, evolution, stages);
        }
        else
        {
          problem = std::make_unique<FokkerPlanckProblem>(fe_scene);
          if (level == 0)
            announce(record, fe_scene, *problem);
          outcome = stationary ? solve_stationary(record, fe_scene, *problem)
                               : evolve_in_time(record, fe_scene, *problem, level == 0);
        }
        if (outcome.interrupted)
        {
          // What is complete: the state and the timeseries at the last output
          // time (t_end in the summary says which).
          add_results(record.summary(), fe_scene, *problem, outcome);
          record.add_file("timeseries.csv", outcome.timeseries);
          record.finish_interrupted(evolve_state(outcome));
        }
        // A staged run's second runs replay its stage meshes. The run itself
        // is complete here: a second solve that fails costs the estimate,
        // never the results (the summary and a warning say why).
        estimate_missing.clear();
        estimate = will_estimate ? try_estimate(record,
                                                fe_scene,
                                                *problem,
                                                outcome,
                                                staged ? &evolution : nullptr,
                                                stationary,
                                                times,
                                                estimate_missing)
                                 : nullptr;
        if (!stationary && interrupt_requested())
        {
          // Interrupted during the error estimate: the evolution itself is
          // complete and its checkpoint holds every output time, so --resume
          // integrates nothing and estimates again.
          add_results(record.summary(), fe_scene, *problem, outcome);
          record.add_file("timeseries.csv", outcome.timeseries);
          record.finish_interrupted(evolve_state(outcome));
        }
        // Without an estimate the target cannot be judged: the level's
        // results stand, and the summary's target block says so.
        if (!targeted || !estimate)
          break;
        const double M = scene.physics.intruder_mass;
        Level        l{resolution_of(fe_scene),
                problem->n_dofs(),
                relative_errors(estimate->total(), outcome.last, M),
                level_watch.seconds()};
        levels.push_back(l);
        const auto space  = relative_errors(estimate->space.error, outcome.last, M),
                   time   = relative_errors(estimate->time.error, outcome.last, M);
        double      worst = 0, worst_space = 0, worst_time = 0;
        std::string worst_name;
        for (const auto &name : accuracy.quantities)
        {
          if (get(l.relative, name) >= worst)
          {
            worst      = get(l.relative, name);
            worst_name = name;
          }
          worst_space = std::max(worst_space, get(space, name));
          worst_time  = std::max(worst_time, get(time, name));
        }
        if (worst <= accuracy.target)
          break;
        std::ostringstream why;
        why << std::setprecision(3)
            << "Accuracy/Target relative error = " << accuracy.target
            << " not reached: the estimate of "
            << (worst_name == "P_L1"            ? "P (L1)"
                : worst_name == "mean_velocity" ? "mean velocity"
                                                : worst_name)
            << " is " << worst << " (space " << worst_space << ", time " << worst_time
            << ") at " << problem->n_dofs() << " dofs after " << levels.size()
            << " level(s); ";
        // A level that did not lower the estimate by 10% meets a floor the
        // refinement does not reach (round-off, a truncated domain): stop
        // rather than refine on.
        if (levels.size() >= 2)
        {
          double before = 0;
          for (const auto &name : accuracy.quantities)
            before = std::max(before, get(levels[levels.size() - 2].relative, name));
          if (worst > 0.9 * before)
          {
            why << "the last refinement lowered it only from " << before
                << ": a floor (round-off or the domain) the refinement does not "
                   "reach; raise the target";
            AssertThrow(false, dealii::ExcMessage(why.str()));
          }
        }
        if (levels.size() >= accuracy.max_levels)
        {
          why << "Accuracy/Maximum levels = " << accuracy.max_levels
              << " reached; raise it or the target";
          AssertThrow(false, dealii::ExcMessage(why.str()));
        }
        const Resolution next = next_resolution(
            l.resolution, worst_space, worst_time, accuracy.target, max_degree);
        const double dofs = predicted_dofs(l.resolution, problem->n_dofs(), next);
        if (dofs > accuracy.dof_budget)
        {
          why << "the next level (Cells per thermal speed "
              << next.cells_per_thermal_speed << ", degree " << next.degree
              << ") needs about " << dofs
              << " dofs, above Accuracy/Dof budget = " << accuracy.dof_budget
              << "; raise the budget or the target";
          AssertThrow(false, dealii::ExcMessage(why.str()));
        }
        if (!stationary && next.relative_tolerance < min_rtol)
        {
          why << "the time error needs Time stepping/Relative tolerance below "
              << min_rtol << ", the smallest ARKODE accepts; raise the target";
          AssertThrow(false, dealii::ExcMessage(why.str()));
        }
        if (record.talk())
          std::cout << std::setprecision(3) << "granbath: level " << levels.size()
                    << ": " << problem->n_dofs() << " dofs, relative error of "
                    << worst_name << " " << worst << " > " << accuracy.target
                    << "; next: Cells per thermal speed "
                    << next.cells_per_thermal_speed << ", degree " << next.degree
                    << tolerance_text(next.relative_tolerance) << "\n";
        // The next level's scene; the old problem's memory goes first.
        problem.reset();
        apply(next, fe_scene);
      }
      check_domain(record, fe_scene, *problem, outcome.last);
      check_resolution(record, fe_scene, outcome.last);
      check_initial_projection(record, fe_scene, outcome);
      add_results(record.summary(), fe_scene, *problem, outcome);
      add_estimate(record.summary(), estimate.get());
      record.summary()["error_estimate_missing"] =
          estimate_missing.empty() ? nlohmann::json()
                                   : nlohmann::json(estimate_missing);
      record.summary()["mesh_stages"] = staged ? stages : nlohmann::json();
      if (targeted)
      {
        nlohmann::json levels_json = nlohmann::json::array();
        for (const auto &l : levels)
          levels_json.push_back(to_json(l));
        record.summary()["target"] = {{"relative_error", accuracy.target},
                                      {"quantities", accuracy.quantities},
                                      {"levels", levels_json},
                                      {"dof_budget", accuracy.dof_budget},
                                      {"reached", estimate != nullptr}};
      }
      record.add_file("timeseries.csv", outcome.timeseries);
      add_plot(record, *problem, outcome.final_state, outcome.last, stationary, staged);
      const double wall    = record.elapsed_seconds();
      const auto   summary = record.finish();
      if (record.talk())
        print_result(record,
                     scene,
                     fe_scene,
                     *problem,
                     outcome.last,
                     estimate.get(),
                     targeted ? &levels : nullptr,
                     accuracy.target,
                     wall,
                     tolerance_text);
      return summary;
    }

    /// A SIGINT/SIGTERM is polled in every task (docs/stability.md,
    /// "Interruption and resume"). An evolve stops at its last output time
    /// (run_levels handles it). Where nothing is complete yet (the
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
        return run_levels(scene, record, stationary);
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
    t.declare_parameters = declare_accuracy;
    t.validate           = [](Scene &s)
    {
      validate_accuracy(s);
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
    t.run        = [](const Scene &s, const RunOptions &o) { return run(s, o, true); };
    t.quantities = fe_quantities;
    return t;
  }
} // namespace granbath::tasks
