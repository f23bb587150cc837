#include "adaptive_evolution.h"

#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>
#include <meshes/stage_planner.h>
#include <meshes/velocity_mesh.h>
#include <solver/density_map.h>

#include <deal.II/base/exceptions.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    using meshes::Moments;

    /// The stationary reference in scaled units: mean and unit variance.
    template <int dim>
    Moments<dim>
    reference_moments(const FeSettings &settings)
    {
      const auto   theory = settings.reference_theory();
      const double vs     = std::sqrt(theory.T_tr / settings.physics.intruder_mass);
      Moments<dim> m;
      for (unsigned int d = 0; d < dim; ++d)
        m[d] = theory.mean_velocity[d] / vs;
      m[dim] = 1.0;
      return m;
    }

    template <int dim>
    Moments<dim>
    initial_moments(const FeSettings &settings)
    {
      const auto   theory = settings.reference_theory();
      const double vs     = std::sqrt(theory.T_tr / settings.physics.intruder_mass);
      Moments<dim> m;
      for (unsigned int d = 0; d < dim; ++d)
        m[d] = settings.initial.mean[d] / vs;
      m[dim] = settings.initial.temperature / theory.T_tr;
      return m;
    }

    /// A stage's recorded moments (EvolutionStage::from, to) as the planner's.
    template <int dim>
    Moments<dim>
    as_moments(const std::vector<double> &m)
    {
      AssertThrow(m.size() == dim + 1,
                  ExcMessage("a mesh stage records " + std::to_string(m.size()) +
                             " moments, not d + 1 = " + std::to_string(dim + 1) +
                             "; run the scene afresh"));
      Moments<dim> a;
      std::copy(m.begin(), m.end(), a.begin());
      return a;
    }

    /// A stage's design from the planner's moments: the recorded form.
    template <int dim>
    std::vector<double>
    recorded(const Moments<dim> &m)
    {
      return {m.begin(), m.end()};
    }

    /// The stage planner's prediction for the scene: the Gaussian closure's
    /// variance where the active effects declare that the temperature
    /// follows it and the gas is at rest (the closure's assumption).
    meshes::MomentPrediction
    moment_prediction(const FeSettings &settings)
    {
      const auto &u = settings.physics.gas_mean_velocity;
      const bool  closure =
          scene_effect_properties(settings).temperature_by_closure &&
          std::all_of(u.begin(), u.end(), [](double x) { return x == 0; });
      const auto theory = settings.reference_theory();
      return meshes::MomentPrediction(settings.physics,
                                      settings.gas_state(),
                                      settings.bath,
                                      theory.T_tr,
                                      theory.relaxation_time(),
                                      closure);
    }

    void
    add(TimeIntegrationStatistics &total, const TimeIntegrationStatistics &s)
    {
      total.n_steps += s.n_steps;
      total.n_rhs_evaluations += s.n_rhs_evaluations;
      total.n_linear_solves += s.n_linear_solves;
      total.n_factorizations += s.n_factorizations;
      total.n_krylov_iterations += s.n_krylov_iterations;
      total.n_mass_solves += s.n_mass_solves;
      total.wall_time_s += s.wall_time_s;
      total.factorization_time_s += s.factorization_time_s;
      total.linear_solve_time_s += s.linear_solve_time_s;
      total.mass_solve_time_s += s.mass_solve_time_s;
    }
  } // namespace

  template <int dim>
  bool
  far_from_stationary(const FeSettings &settings, const double max_static_ratio)
  {
    const auto &m = settings.mesh;
    if (!settings.starts_from_initial_condition ||
        settings.initial.type != InitialConditionSettings::Type::gaussian ||
        m.half_width > 0 || m.core_half_width > 0)
      return false;
    if (scene_effect_properties(settings).has_jump_kernel)
      return false;
    const Moments<dim> ref   = reference_moments<dim>(settings);
    Moments<dim>       start = initial_moments<dim>(settings);
    const double       s0    = std::sqrt(start[dim]);
    const double       sigmas =
        m.core_sigmas > 0 ? std::min(m.core_sigmas, m.n_sigmas) : m.n_sigmas;
    // The covered states: the reference (width 1) and the start (width s0).
    start[dim]             = s0;
    const auto   box       = meshes::covering_box<dim>({ref, start}, sigmas);
    const double narrowest = std::min(1.0, s0);
    double       ratio     = 0;
    for (unsigned int d = 0; d < dim; ++d)
      ratio = std::max(ratio, (box[d][1] - box[d][0]) / (2 * sigmas * narrowest));
    return ratio > max_static_ratio;
  }

  namespace
  {
    /// The stage to run next: the checkpoint's current one (resuming), the
    /// replayed run's, or one planned from where P is now.
    template <int dim>
    EvolutionStage
    next_stage(const std::size_t                n_done,
               const StagedStart               &start,
               const bool                       resuming,
               const double                     t,
               const Moments<dim>              &now,
               const Moments<dim>              &ref,
               const std::vector<double>       &output_times,
               const AdaptiveEvolutionSettings &adaptive,
               const meshes::MomentPrediction  &predict)
    {
      EvolutionStage stage;
      if (resuming)
        return start.resume->stages.back();
      if (start.replay != nullptr)
      {
        AssertThrow(n_done < start.replay->size(),
                    ExcMessage("internal: the replayed stages end before the run"));
        const auto &r = (*start.replay)[n_done];
        stage.t_start = r.t_start;
        stage.t_end   = r.t_end;
        stage.from    = r.from;
        stage.to      = r.to;
        stage.weight  = r.weight;
        return stage;
      }
      const double t_end = output_times.back();
      const double dt =
          meshes::stage_length(now, ref, t_end - t, adaptive.limits, predict);
      double t1 = t + dt;
      if (t_end - t1 <= 1e-12 * t_end)
        t1 = t_end;
      // A stage end within round-off of an output time is that output time.
      for (const double o : output_times)
        if (std::abs(o - t1) <= 1e-9 * std::max(1.0, o))
          t1 = o;
      stage.t_start = t;
      stage.t_end   = t1;
      stage.from    = recorded<dim>(now);
      stage.to      = recorded<dim>(predict(now, ref, t1 - t));
      return stage;
    }

    /// What the memory guard and the progress line call the stage.
    std::string
    stage_label(const std::size_t number, const EvolutionStage &stage)
    {
      std::ostringstream label;
      label << "mesh stage " << number << " (t = " << std::setprecision(3)
            << stage.t_start << " to " << stage.t_end << " relaxation times)";
      return label.str();
    }

    /// The stage's problem, its mesh designed from the stage's two ends.
    /// \p old_P: the previous stage's P, whose tails the choice of the
    /// unknown's weight looks at (MeshDesign::start_density), if any.
    template <int dim>
    std::shared_ptr<const FokkerPlanckProblem<dim>>
    build_stage_problem(const FeSettings                                &settings,
                        const AdaptiveEvolutionSettings                 &adaptive,
                        const EvolutionStage                            &stage,
                        const std::string                               &label,
                        const std::function<double(const Point<dim> &)> &old_P)
    {
      const Moments<dim> from = as_moments<dim>(stage.from),
                         to   = as_moments<dim>(stage.to);
      // The covered states: each end's mean and thermal speed.
      Moments<dim> from_width = from, to_width = to;
      from_width[dim] = std::sqrt(from[dim]);
      to_width[dim]   = std::sqrt(to[dim]);
      MeshDesign<dim> design{{from_width, to_width}, from, old_P, stage.weight, label};
      // A narrowing stage on the Gaussian ratio ends with h = P/w a Gaussian
      // of 1.29 times P's width (AdaptiveEvolutionSettings): Q4 on cells of
      // one thermal speed undershoots its tail to -5e-8 of max P, one degree
      // more holds -2e-9 (docs/stability.md, "Narrowing stages").
      // The unknown is asked first (FokkerPlanckProblem::unknown_on: the mesh
      // without its assembly), so that the stage is assembled once.
      FeSettings stage_settings = settings;
      if (to[dim] < from[dim] && adaptive.narrowing_degree_increase > 0 &&
          FokkerPlanckProblem<dim>::unknown_on(settings, design) ==
              Unknown::gaussian_ratio)
        stage_settings.degree += adaptive.narrowing_degree_increase;
      return std::make_shared<const FokkerPlanckProblem<dim>>(stage_settings, design);
    }

    /// P of \p h_old on \p previous's mesh, L2 projected onto \p problem's,
    /// its discrete mass restored by a rescale; \p stage records the
    /// relative change of P and the mass defect the rescale restored.
    template <int dim>
    Vector<double>
    transfer(const FokkerPlanckProblem<dim>                  &previous,
             const Vector<double>                            &h_old,
             const std::function<double(const Point<dim> &)> &old_P,
             const FokkerPlanckProblem<dim>                  &problem,
             EvolutionStage                                  &stage)
    {
      Vector<double> h = problem.project_density(old_P, problem.get_fe().degree + 2);
      const double   old_mass = previous.discrete_mass(h_old);
      const double   new_mass = problem.discrete_mass(h);
      const double   old_norm =
          previous.l2_distance(h_old, [](const Point<dim> &) { return 0.0; });
      stage.transfer_error       = problem.l2_distance(h, old_P) / old_norm;
      stage.transfer_mass_defect = 1 - new_mass / old_mass;
      h *= old_mass / new_mass;
      return h;
    }

    /// The times a stage integrates to: its output times after \p t0 and
    /// its end (which may not be one), with which of them are output times.
    std::pair<std::vector<double>, std::vector<bool>>
    stage_times(const std::vector<double> &output_times,
                const double               t0,
                const double               t1)
    {
      std::vector<double> times;
      std::vector<bool>   is_output;
      for (const double o : output_times)
        if (o > t0 && o < t1)
        {
          times.push_back(o);
          is_output.push_back(true);
        }
      if (t1 > t0)
      {
        times.push_back(t1);
        is_output.push_back(std::find(output_times.begin(), output_times.end(), t1) !=
                            output_times.end());
      }
      return {times, is_output};
    }

    /// ARKODE's tolerances for a stage. The absolute tolerance acts on P',
    /// whose peak is 1/var times the stationary one: scaled with the stage's
    /// highest peak, it asks the same accuracy relative to the distribution
    /// as at the stationary state. Unscaled, a cold start (width 0.015)
    /// asked for 1e-15 of its peak in the tails and stage 1 took ~600 steps;
    /// a hot one (var 1e4) only 1e-7, and a2 carried its time error (docs/
    /// stability.md, "Narrowing stages").
    template <int dim>
    TimeSteppingSettings
    stage_time_settings(const FeSettings               &settings,
                        const FokkerPlanckProblem<dim> &problem,
                        const EvolutionStage           &stage)
    {
      TimeSteppingSettings time = problem.time_settings(settings.time);
      time.absolute_tolerance /= std::min(stage.from.back(), stage.to.back());
      return time;
    }
    /// Integrates the stage's state \p h on \p problem from \p t0 to the
    /// stage's end, calling \p observer at the output times (and at t = 0
    /// where \p integration observes the start) with the statistics of the
    /// whole run so far (\p result: the stages done); \p observed becomes
    /// the problem of the last observation.
    template <int dim>
    TimeIntegrationStatistics
    integrate_stage(const FeSettings                                      &settings,
                    const std::shared_ptr<const FokkerPlanckProblem<dim>> &problem,
                    const EvolutionStage                                  &stage,
                    const std::vector<double>                             &output_times,
                    const double                                           t0,
                    const IntegrationStart                                &integration,
                    const AdaptiveEvolution<dim>                          &result,
                    Vector<double>                                        &h,
                    const StageObserver<dim>                              &observer,
                    std::shared_ptr<const FokkerPlanckProblem<dim>>       &observed)
    {
      const auto  schedule  = stage_times(output_times, t0, stage.t_end);
      const auto &times     = schedule.first;
      const auto &is_output = schedule.second;
      if (times.empty())
        return integration.statistics;
      const TimeIntegrationStatistics before = result.stats;
      unsigned int                    call   = 0;
      return integrate_linear_system(
          problem->mass_matrix(),
          problem->discrete_operator(),
          stage_time_settings(settings, *problem, stage),
          problem->dof_weights(),
          t0,
          times,
          h,
          [&](const double                     tt,
              const Vector<double>            &y,
              const TimeIntegrationStatistics &s)
          {
            const unsigned int k = call++;
            if (!(integration.observe_start && k == 0) &&
                !is_output[k - (integration.observe_start ? 1 : 0)])
              return;
            TimeIntegrationStatistics so_far = before;
            add(so_far, s);
            StagedState where{tt, result.stages, before, s};
            where.stages.push_back(stage);
            where.stages.back().n_steps = s.n_steps;
            observed                    = problem;
            observer(*problem, tt, y, so_far, where);
          },
          integration);
    }

    /// A resumed run's stages done and their statistics, from the
    /// checkpoint; returns where its current stage starts.
    template <int dim>
    double
    take_completed_stages(const StagedStart &start, AdaptiveEvolution<dim> &result)
    {
      const auto &r = *start.resume;
      AssertThrow(!r.stages.empty() && start.resume_y != nullptr,
                  ExcMessage("the checkpoint holds no mesh stage; run the scene "
                             "afresh"));
      result.stages.assign(r.stages.begin(), r.stages.end() - 1);
      result.stats = r.completed;
      return r.stages.back().t_start;
    }

    /// What the stage's problem is, for the summary and a rebuild.
    template <int dim>
    void
    record_mesh(const FokkerPlanckProblem<dim> &problem, EvolutionStage &stage)
    {
      stage.n_dofs          = problem.n_dofs();
      stage.n_cells         = problem.n_cells();
      stage.degree          = problem.get_fe().degree;
      stage.weight          = problem.weight_choice();
      stage.start           = stage.from;
      stage.start.back()    = std::sqrt(stage.from.back());
      stage.assembly_time_s = problem.assembly_time_s();
    }

    /// The checkpoint's state, which must be on \p problem's mesh.
    template <int dim>
    Vector<double>
    resumed_state(const StagedStart &start, const FokkerPlanckProblem<dim> &problem)
    {
      AssertThrow(start.resume_y->size() == problem.n_dofs(),
                  ExcMessage("the checkpoint does not fit this scene's mesh stage; "
                             "run the scene afresh"));
      return *start.resume_y;
    }

    /// The stage's line on stderr (Progress).
    template <int dim>
    void
    report_stage(const std::string              &label,
                 const EvolutionStage           &stage,
                 const FokkerPlanckProblem<dim> &problem)
    {
      std::cerr << "granbath: " << label << ": " << stage.n_dofs << " dofs (Q"
                << stage.degree << "), width " << std::setprecision(4)
                << stage.start.back() << " thermal speeds at ";
      for (unsigned int d = 0; d < dim; ++d)
        std::cerr << (d > 0 ? ", " : "") << stage.from[d];
      std::cerr << ", unknown " << problem.unknown_description() << std::endl;
    }
  } // namespace

  template <int dim>
  AdaptiveEvolution<dim>
  evolve_adaptively(const FeSettings                &settings,
                    const AdaptiveEvolutionSettings &adaptive,
                    const std::vector<double>       &output_times,
                    const StageObserver<dim>        &observer,
                    const StagedStart               &start)
  {
    AssertThrow(settings.initial.type == InitialConditionSettings::Type::gaussian,
                ExcMessage("Mesh/Adapt in time = true needs Initial condition/Type = "
                           "gaussian (the first stage's mesh is designed from its "
                           "mean and temperature); set Adapt in time = false"));
    AssertThrow(settings.mesh.half_width == 0 && settings.mesh.core_half_width == 0,
                ExcMessage("Mesh/Adapt in time = true designs each stage's domain: "
                           "set Mesh/Domain half width = 0 and Mesh/Core half width = "
                           "0, or Adapt in time = false"));
    AdaptiveEvolution<dim> result;
    if (output_times.empty())
      return result;
    const Moments<dim> ref      = reference_moments<dim>(settings);
    const auto         predict  = moment_prediction(settings);
    Moments<dim>       now      = initial_moments<dim>(settings);
    const double       t_end    = output_times.back();
    double             t        = 0;
    bool               resuming = start.resume != nullptr;
    if (resuming)
      t = take_completed_stages(start, result);
    // The previous stage (the transfer's source) and the stage of the last
    // output time observed (what an interrupted run reports).
    std::shared_ptr<const FokkerPlanckProblem<dim>> previous, observed;
    while (t < t_end)
    {
      // At a stage boundary an interruption stops before the next assembly.
      if (observed != nullptr && interrupt_requested())
      {
        result.interrupted = true;
        result.problem     = observed;
        return result;
      }
      EvolutionStage    stage = next_stage<dim>(result.stages.size(),
                                             start,
                                             resuming,
                                             t,
                                             now,
                                             ref,
                                             output_times,
                                             adaptive,
                                             predict);
      const double      t1    = stage.t_end;
      const std::string label = stage_label(result.stages.size() + 1, stage);
      std::optional<DensityEvaluator<dim>>      old_density;
      std::function<double(const Point<dim> &)> old_P;
      if (previous != nullptr && !resuming)
      {
        old_density.emplace(*previous, result.state);
        old_P = [&old_density](const Point<dim> &v) { return old_density->scaled(v); };
      }
      const auto problem =
          build_stage_problem<dim>(settings, adaptive, stage, label, old_P);

      record_mesh(*problem, stage);
      Vector<double> h =
          resuming ? resumed_state(start, *problem)
          : previous == nullptr
              ? problem->initial_condition()
              : transfer(*previous, result.state, old_P, *problem, stage);
      // The checkpoint's state is this stage's: the last one observed until
      // the run reaches its next output time.
      if (resuming)
        observed = problem;
      if (settings.progress)
        report_stage(label, stage, *problem);

      IntegrationStart integration;
      // t = 0 is observed once, on the first stage of a fresh run.
      integration.observe_start = !resuming && previous == nullptr;
      if (resuming)
        integration.statistics = start.resume->stage;
      const double                    t0 = resuming ? start.resume->t : stage.t_start;
      const TimeIntegrationStatistics stats = integrate_stage<dim>(settings,
                                                                   problem,
                                                                   stage,
                                                                   output_times,
                                                                   t0,
                                                                   integration,
                                                                   result,
                                                                   h,
                                                                   observer,
                                                                   observed);
      if (stats.interrupted)
      {
        // The segment the signal came in is discarded: the run stands at
        // its last output time, which the observer has seen.
        result.interrupted = true;
        result.problem     = observed;
        return result;
      }
      add(result.stats, stats);
      stage.n_steps = stats.n_steps;
      result.stages.push_back(stage);

      // Measure where the distribution went: the next mesh follows it.
      const Diagnostics d = problem->diagnostics(h, t1);
      const auto       &u = problem->units();
      for (unsigned int i = 0; i < dim; ++i)
        now[i] = d.mean_velocity[i] / u.velocity;
      now[dim]     = d.T_tr / u.T_ref;
      previous     = problem;
      result.state = std::move(h);
      t            = t1;
      resuming     = false;
    }
    result.problem = previous;
    return result;
  }

  template <int dim>
  ErrorEstimate
  estimate_staged_errors(const FeSettings             &settings,
                         const AdaptiveEvolution<dim> &fine,
                         const Diagnostics            &d,
                         const std::vector<double>    &output_times)
  {
    const double t_end = output_times.back();
    // A run relaxed by t_end ends at the stationary state of its last
    // stage's discretisation, whatever the earlier stages left (their
    // errors decay with the transient): it is estimated there on
    // stationary solves, as on one mesh. Replaying the horizon instead
    // holds the tighter tolerances over hundreds of steps at the stationary
    // state, where the error test can fail on the stage solves' round-off
    // (fuzz-long draw 16: status -3 at t = 101 of 1952, docs/stability.md).
    const Transient transient = transient_at_end(*fine.problem, t_end, false);
    if (is_relaxed(transient, settings.time))
    {
      const auto enrich = [&]
      {
        const AdaptiveEvolutionSettings same_degree{{}, 0};
        return build_stage_problem<dim>(enriched_settings(settings, *fine.problem),
                                        same_degree,
                                        fine.stages.back(),
                                        "the error estimate's last stage",
                                        {});
      };
      return relaxed_errors<dim>(settings,
                                 *fine.problem,
                                 enrich,
                                 fine.state,
                                 d,
                                 t_end,
                                 transient,
                                 "the last stage's mesh",
                                 {true, true});
    }
    ErrorEstimate            estimate;
    const StagedStart        replay{nullptr, nullptr, &fine.stages};
    const StageObserver<dim> none = [](const FokkerPlanckProblem<dim> &,
                                       double,
                                       const Vector<double> &,
                                       const TimeIntegrationStatistics &,
                                       const StagedState &) {};
    {
      // The same stage meshes one degree higher.
      const Stopwatch stopwatch;
      FeSettings      enriched = settings;
      enriched.degree          = settings.degree + 1;
      enriched.progress        = false;
      const auto second        = evolve_adaptively<dim>(
          enriched, AdaptiveEvolutionSettings{}, output_times, none, replay);
      if (second.interrupted)
        return estimate;
      auto &part = estimate.space;
      part.difference =
          quantity_differences(d, second.problem->diagnostics(second.state, t_end));
      part.difference.P_L1 =
          l1_distance(*second.problem, second.state, *fine.problem, fine.state);
      part.n_dofs = second.problem->n_dofs();
      part.method = "second staged run with Discretization/Element degree = " +
                    std::to_string(enriched.degree) + " on the same stage meshes";
      scale_to_error(part, space_estimate_factor);
      part.cost_s = stopwatch.seconds();
    }
    {
      // The same stage meshes, both tolerances tighter.
      const Stopwatch stopwatch;
      FeSettings      tight = settings;
      tight.progress        = false;
      tight.time            = tightened_tolerances(settings.time);
      const auto second     = evolve_adaptively<dim>(
          tight, AdaptiveEvolutionSettings{}, output_times, none, replay);
      if (second.interrupted)
        return estimate;
      auto &part = estimate.time;
      part.difference =
          quantity_differences(d, second.problem->diagnostics(second.state, t_end));
      part.difference.P_L1 =
          l1_distance(*fine.problem, fine.state, *second.problem, second.state);
      part.n_dofs = fine.problem->n_dofs();
      std::ostringstream m;
      m << "second staged run with Time stepping/Relative tolerance = "
        << tight.time.relative_tolerance
        << ", Absolute tolerance = " << tight.time.absolute_tolerance
        << " on the same stage meshes";
      part.method = m.str();
      scale_to_error(part, time_estimate_factor);
      part.cost_s = stopwatch.seconds();
    }
    return estimate;
  }

  template bool
  far_from_stationary<2>(const FeSettings &, double);
  template AdaptiveEvolution<2>
  evolve_adaptively<2>(const FeSettings &,
                       const AdaptiveEvolutionSettings &,
                       const std::vector<double> &,
                       const StageObserver<2> &,
                       const StagedStart &);
  template ErrorEstimate
  estimate_staged_errors<2>(const FeSettings &,
                            const AdaptiveEvolution<2> &,
                            const Diagnostics &,
                            const std::vector<double> &);
  template bool
  far_from_stationary<3>(const FeSettings &, double);
  template AdaptiveEvolution<3>
  evolve_adaptively<3>(const FeSettings &,
                       const AdaptiveEvolutionSettings &,
                       const std::vector<double> &,
                       const StageObserver<3> &,
                       const StagedStart &);
  template ErrorEstimate
  estimate_staged_errors<3>(const FeSettings &,
                            const AdaptiveEvolution<3> &,
                            const Diagnostics &,
                            const std::vector<double> &);
} // namespace granbath
