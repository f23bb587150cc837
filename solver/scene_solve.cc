#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>
#include <solver/scene_solve.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/utilities.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace granbath
{
  std::string
  target_quantity_key(const TargetQuantity q)
  {
    switch (q)
    {
    case TargetQuantity::T_tr:
      return "T_tr";
    case TargetQuantity::a2:
      return "a2";
    case TargetQuantity::mean_velocity:
      return "mean_velocity";
    case TargetQuantity::P_L1:
      return "P_L1";
    }
    return "";
  }

  double
  error_of(const QuantityErrors &e, const TargetQuantity q)
  {
    switch (q)
    {
    case TargetQuantity::T_tr:
      return e.T_tr;
    case TargetQuantity::a2:
      return e.a2;
    case TargetQuantity::mean_velocity:
      return e.mean_velocity;
    case TargetQuantity::P_L1:
      return e.P_L1;
    }
    return 0;
  }

  void
  AccuracySettings::declare_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Accuracy");
    {
      prm.declare_entry(
          "Error estimate",
          "auto",
          Selection(choice_pattern(estimate_words)),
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
          "each of 'Target quantities' is below this value: "
          "T_tr_error/T_tr, a2_error, mean_velocity_error/sqrt(T_tr/M), "
          "P_L1_error.");
      prm.declare_entry("Target quantities",
                        "T_tr",
                        MultipleSelection("T_tr|a2|mean velocity|P"),
                        "The quantities whose estimate must meet 'Target "
                        "relative error' (P: its L1 error).");
      prm.declare_entry("Dof budget",
                        "1000000",
                        Double(100),
                        "The target accuracy stops with an error (exit status 1, "
                        "nothing written) instead of solving a level with more "
                        "degrees of freedom than this (predicted from the level "
                        "before; the memory of the direct solver grows with it).");
      prm.declare_entry("Maximum levels",
                        "6",
                        Integer(1, 20),
                        "The target accuracy stops with an error (exit status 1, "
                        "nothing written) after this many solves without reaching "
                        "the target.");
    }
    prm.leave_subsection();
  }

  AccuracySettings
  AccuracySettings::parse_parameters(dealii::ParameterHandler *handler)
  {
    AccuracySettings a;
    if (handler == nullptr)
      return a;
    auto &prm = *handler;
    prm.enter_subsection("Accuracy");
    a.estimate   = parse_choice(prm.get("Error estimate"), estimate_words);
    a.target     = prm.get_double("Target relative error");
    a.dof_budget = prm.get_double("Dof budget");
    a.max_levels = prm.get_integer("Maximum levels");
    a.quantities.clear();
    for (const auto &q :
         dealii::Utilities::split_string_list(prm.get("Target quantities")))
      a.quantities.push_back(q == "mean velocity" ? TargetQuantity::mean_velocity
                             : q == "P"           ? TargetQuantity::P_L1
                             : q == "a2"          ? TargetQuantity::a2
                                                  : TargetQuantity::T_tr);
    prm.leave_subsection();
    return a;
  }

  Resolution
  resolution_of(const FeSettings &s)
  {
    return {s.mesh.cells_per_thermal_speed,
            s.degree,
            s.time.relative_tolerance,
            s.time.absolute_tolerance};
  }

  void
  apply(const Resolution &r, FeSettings &s)
  {
    s.mesh.cells_per_thermal_speed = r.cells_per_thermal_speed;
    s.degree                       = r.degree;
    s.time.relative_tolerance      = r.relative_tolerance;
    s.time.absolute_tolerance      = r.absolute_tolerance;
  }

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

  template <int dim>
  bool
  evolves_in_stages(const FeSettings &settings)
  {
    return settings.mesh.adapt_in_time == MeshSettings::AdaptInTime::on ||
           (settings.mesh.adapt_in_time == MeshSettings::AdaptInTime::automatic &&
            far_from_stationary<dim>(settings));
  }

  namespace
  {
    /// The largest Discretization/Element degree a scene accepts.
    constexpr unsigned int max_degree = 6;
    /// Below about 100 roundoffs ARKODE refuses the tolerance (app/scene.cc).
    constexpr double min_rtol = 1e-13;

    /// The bookkeeping of every output time: the diagnostics, the mass
    /// drift, and the state the checkpoint holds.
    template <int dim>
    Diagnostics
    observe(const FokkerPlanckProblem<dim>  &problem,
            const double                     t,
            const dealii::Vector<double>    &y,
            const TimeIntegrationStatistics &s,
            EvolutionState                  &state)
    {
      const Diagnostics d = problem.diagnostics(y, t);
      if (state.n_observed++ == 0)
        state.initial_mass = d.mass;
      state.max_mass_drift =
          std::max(state.max_mass_drift,
                   std::abs(d.mass - state.initial_mass) / state.initial_mass);
      state.t     = t;
      state.y     = y;
      state.stats = s;
      return d;
    }

    template <int dim>
    void
    solve_stationary(const FokkerPlanckProblem<dim> &problem,
                     SolveObserver<dim>             &observer,
                     SceneSolution<dim>             &out)
    {
      const Stopwatch stopwatch;
      const auto      h = observer.stationary_solve(
          problem.n_dofs(), [&] { return problem.stationary_solution(); });
      stop_if_interrupted("the stationary solve");
      out.solve_seconds = stopwatch.seconds();
      out.last          = problem.diagnostics(h, 0.0);
      out.last.t        = std::numeric_limits<double>::infinity();
      observer.stationary_state(problem, h, out.last);
      out.final_state = h;
    }

    /// Evolve from the initial condition, or from \p resume: the integrator
    /// restarts at output times (solver/time_integrator.h), so the continued
    /// run takes the same steps. On an interruption the answer is the state
    /// at the last output time.
    template <int dim>
    void
    evolve_on_one_mesh(const FeSettings               &settings,
                       const FokkerPlanckProblem<dim> &problem,
                       const EvolutionState           *resume,
                       SolveObserver<dim>             &observer,
                       SceneSolution<dim>             &out)
    {
      EvolutionState &state  = out.evolution;
      auto            h      = problem.initial_condition();
      out.initial_projection = problem.initial_projection_report();
      out.initial_T_tr       = problem.diagnostics(h, 0.0).T_tr;
      if (const auto &p = *out.initial_projection; p.limited)
        observer.initial_projection_limited(p, out.initial_T_tr);
      auto             times = output_times(settings.time);
      IntegrationStart start;
      if (resume != nullptr)
      {
        AssertThrow(resume->y.size() == h.size() && resume->n_observed >= 1 &&
                        resume->n_observed - 1 <= times.size(),
                    dealii::ExcMessage("the checkpoint does not fit this scene's "
                                       "mesh; run the scene afresh"));
        state = *resume;
        h     = resume->y;
        times.erase(times.begin(), times.begin() + (state.n_observed - 1));
        out.last            = problem.diagnostics(h, state.t);
        start.statistics    = state.stats;
        start.observe_start = false;
      }
      const auto stats = integrate_linear_system(
          problem.mass_matrix(),
          problem.discrete_operator(),
          problem.time_settings(settings.time),
          problem.dof_weights(),
          state.t,
          times,
          h,
          [&](const double                     t,
              const dealii::Vector<double>    &y,
              const TimeIntegrationStatistics &s)
          {
            out.last = observe(problem, t, y, s, state);
            observer.output_time(problem, state, out.last);
          },
          start);
      out.final_state = h;
      out.interrupted = stats.interrupted;
      if (!stats.interrupted)
        state.stats = stats;
      else // the counts at the last output time, as the checkpoint has them
        state.stats.wall_time_s = stats.wall_time_s;
    }

    /// Evolution on stage meshes that follow the distribution
    /// (solver/adaptive_evolution.h), from the initial condition or from
    /// \p resume; \p evolution is what the error estimate replays.
    template <int dim>
    void
    evolve_in_stages(const FeSettings       &settings,
                     const EvolutionState   *resume,
                     SolveObserver<dim>     &observer,
                     AdaptiveEvolution<dim> &evolution,
                     SceneSolution<dim>     &out)
    {
      EvolutionState &state = out.evolution;
      StagedStart     start;
      StagedState     resumed_where; // the observer moves state.where on
      if (resume != nullptr)
      {
        AssertThrow(resume->staged,
                    dealii::ExcMessage("the checkpoint is of a run on one mesh, and "
                                       "this scene evolves on stage meshes "
                                       "(Mesh/Adapt in time); run the scene afresh"));
        state          = *resume;
        resumed_where  = resume->where;
        start.resume   = &resumed_where;
        start.resume_y = &resume->y;
      }
      state.staged                         = true;
      const unsigned int n_observed_before = state.n_observed;
      evolution                            = evolve_adaptively<dim>(
          settings,
          AdaptiveEvolutionSettings{},
          output_times(settings.time),
          [&](const FokkerPlanckProblem<dim>  &stage,
              const double                     t,
              const dealii::Vector<double>    &y,
              const TimeIntegrationStatistics &s,
              const StagedState               &where)
          {
            out.last          = observe(stage, t, y, s, state);
            StagedExtremes &e = state.extremes;
            if (!std::isnan(out.last.L2_exact_relative))
              e.max_exact = std::max(e.max_exact, out.last.L2_exact_relative);
            // t = 0 is the projection of the initial condition, the same on
            // a static mesh; t > 0 is what the evolution did.
            double &ratio = t == 0 ? e.initial_ratio : e.min_ratio;
            ratio         = std::min(ratio, out.last.min_P / out.last.max_P);
            state.where   = where;
            observer.output_time(stage, state, out.last);
          },
          start);
      out.problem = evolution.problem;
      // Resumed where nothing was left to observe (e.g. in the error
      // estimate): the state at the checkpoint's output time.
      if (state.n_observed == n_observed_before)
        out.last = out.problem->diagnostics(state.y, state.t);
      if (evolution.interrupted)
      {
        out.interrupted = true;
        return;
      }
      state.stats               = evolution.stats;
      out.final_state           = evolution.state;
      out.stages                = evolution.stages;
      double max_transfer_error = 0;
      for (const auto &st : evolution.stages)
        max_transfer_error = std::max(max_transfer_error, st.transfer_error);
      observer.stages_done(out.stages, max_transfer_error);
    }

    /// The error estimate by second solves (a staged run's replay its stage
    /// meshes). The run itself is complete here: a second solve that fails
    /// costs the estimate, never the results (\p out's estimate_failure says
    /// why).
    template <int dim>
    void
    estimate(const FeSettings             &settings,
             const AdaptiveEvolution<dim> *evolution,
             const bool                    stationary,
             const std::vector<double>    &times,
             SceneSolution<dim>           &out)
    {
      try
      {
        out.estimate = std::make_unique<ErrorEstimate>(
            evolution != nullptr
                ? estimate_staged_errors(settings, *evolution, out.last, times)
                : estimate_errors(settings,
                                  *out.problem,
                                  out.final_state,
                                  out.last,
                                  stationary,
                                  times,
                                  {true, true}));
      }
      catch (const std::exception &)
      {
        out.estimate_failure = std::current_exception();
      }
    }

    /// Degrees of freedom of \p r predicted from the level just solved: the
    /// dofs per axis scale with cells times degree.
    template <int dim>
    double
    predicted_dofs(const Resolution  &now,
                   const unsigned int n_dofs,
                   const Resolution  &r)
    {
      const double per_axis = (r.cells_per_thermal_speed * r.degree) /
                              (now.cells_per_thermal_speed * now.degree);
      double dofs = n_dofs;
      for (unsigned int d = 0; d < dim; ++d)
        dofs *= per_axis;
      return dofs;
    }

    /// The largest relative error over the wanted quantities, with which
    /// quantity it is (the last of equals).
    struct WorstError
    {
      double         total = 0, space = 0, time = 0;
      TargetQuantity quantity = TargetQuantity::T_tr;
    };

    WorstError
    worst_error(const AccuracySettings &accuracy,
                const AccuracyLevel    &l,
                const QuantityErrors   &space,
                const QuantityErrors   &time)
    {
      WorstError w;
      for (const auto q : accuracy.quantities)
      {
        if (error_of(l.relative, q) >= w.total)
        {
          w.total    = error_of(l.relative, q);
          w.quantity = q;
        }
        w.space = std::max(w.space, error_of(space, q));
        w.time  = std::max(w.time, error_of(time, q));
      }
      return w;
    }

    /// The next rung of the ladder after \p levels' last, which missed the
    /// target by \p worst; throws a one-line message where the ladder ends
    /// (a floor the refinement does not reach, the level or dof budget,
    /// ARKODE's smallest tolerance).
    template <int dim>
    Resolution
    next_rung(const AccuracySettings           &accuracy,
              const std::vector<AccuracyLevel> &levels,
              const WorstError                 &worst,
              const bool                        stationary)
    {
      const AccuracyLevel &l    = levels.back();
      const std::string    name = target_quantity_key(worst.quantity);
      std::ostringstream   why;
      why << std::setprecision(3)
          << "Accuracy/Target relative error = " << accuracy.target
          << " not reached: the estimate of "
          << (name == "P_L1"            ? "P (L1)"
              : name == "mean_velocity" ? "mean velocity"
                                        : name)
          << " is " << worst.total << " (space " << worst.space << ", time "
          << worst.time << ") at " << l.n_dofs << " dofs after " << levels.size()
          << " level(s); ";
      // A level that did not lower the estimate by 10% meets a floor the
      // refinement does not reach (round-off, a truncated domain): stop
      // rather than refine on.
      if (levels.size() >= 2)
      {
        double before = 0;
        for (const auto q : accuracy.quantities)
          before = std::max(before, error_of(levels[levels.size() - 2].relative, q));
        if (worst.total > 0.9 * before)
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
          l.resolution, worst.space, worst.time, accuracy.target, max_degree);
      const double dofs = predicted_dofs<dim>(l.resolution, l.n_dofs, next);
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
      return next;
    }
  } // namespace

  template <int dim>
  SceneSolution<dim>
  solve_scene(const FeSettings       &settings,
              const SolveKind         kind,
              const AccuracySettings &accuracy,
              const EvolutionState   *resume,
              SolveObserver<dim>     &observer)
  {
    const bool             stationary = kind == SolveKind::stationary;
    const auto             times      = output_times(settings.time);
    SceneSolution<dim>     out;
    FeSettings            &fe = out.settings; // this level's resolution
    AdaptiveEvolution<dim> evolution;
    fe         = settings;
    out.staged = !stationary && evolves_in_stages<dim>(settings);
    for (unsigned int level = 0;; ++level)
    {
      const Stopwatch level_watch;
      observer.level_started(level);
      const bool will_estimate =
          accuracy.estimate == AccuracySettings::Estimate::on || accuracy.targeted() ||
          (accuracy.estimate == AccuracySettings::Estimate::automatic &&
           !scene_effect_properties(fe).has_jump_kernel);
      fe.estimate_degree = will_estimate ? fe.degree + 1 : 0;
      fe.held_factorizations =
          stationary ? stationary_factorizations : evolve_factorizations;
      // Only the first level continues a checkpoint.
      const EvolutionState *from = level == 0 ? resume : nullptr;
      out.evolution              = EvolutionState{};
      if (out.staged)
      {
        if (level == 0)
          observer.problem_ready(nullptr);
        evolve_in_stages(fe, from, observer, evolution, out);
      }
      else
      {
        out.problem = std::make_shared<FokkerPlanckProblem<dim>>(fe);
        if (level == 0)
          observer.problem_ready(out.problem.get());
        if (stationary)
          solve_stationary(*out.problem, observer, out);
        else
          evolve_on_one_mesh(fe, *out.problem, from, observer, out);
      }
      if (out.interrupted)
        return out;
      out.estimate.reset();
      if (will_estimate)
        estimate(fe, out.staged ? &evolution : nullptr, stationary, times, out);
      // Interrupted during the error estimate: the evolution itself is
      // complete and its checkpoint holds every output time.
      if (!stationary && interrupt_requested())
      {
        out.interrupted = true;
        return out;
      }
      // Without an estimate the target cannot be judged: the level's
      // results stand.
      if (!accuracy.targeted() || !out.estimate)
        return out;
      const double M = settings.physics.intruder_mass;
      out.levels.push_back({resolution_of(fe),
                            out.problem->n_dofs(),
                            relative_errors(out.estimate->total(), out.last, M),
                            level_watch.seconds()});
      const WorstError worst =
          worst_error(accuracy,
                      out.levels.back(),
                      relative_errors(out.estimate->space.error, out.last, M),
                      relative_errors(out.estimate->time.error, out.last, M));
      if (worst.total <= accuracy.target)
        return out;
      const Resolution next = next_rung<dim>(accuracy, out.levels, worst, stationary);
      observer.next_level(out.levels.back(), worst.quantity, worst.total, next);
      // The next level's problem; the old problem's memory goes first.
      out.problem.reset();
      apply(next, fe);
    }
  }

  template bool
  evolves_in_stages<2>(const FeSettings &);
  template SceneSolution<2>
  solve_scene<2>(const FeSettings &,
                 SolveKind,
                 const AccuracySettings &,
                 const EvolutionState *,
                 SolveObserver<2> &);
  template bool
  evolves_in_stages<3>(const FeSettings &);
  template SceneSolution<3>
  solve_scene<3>(const FeSettings &,
                 SolveKind,
                 const AccuracySettings &,
                 const EvolutionState *,
                 SolveObserver<3> &);
} // namespace granbath
