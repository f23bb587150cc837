#include "adaptive_evolution.h"

#include <fe/velocity_mesh.h>
#include <kernels/gaussian_closure.h>
#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>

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
    /// (mean_x, mean_y, variance) in scaled units.
    using Moments = std::array<double, 3>;

    /// The stationary reference in scaled units: mean and unit variance.
    Moments
    reference_moments(const FeSettings &settings)
    {
      const auto   theory = settings.reference_theory();
      const double vs     = std::sqrt(theory.T_tr / settings.physics.intruder_mass);
      return {{theory.mean_velocity[0] / vs, theory.mean_velocity[1] / vs, 1.0}};
    }

    Moments
    initial_moments(const FeSettings &settings)
    {
      const auto   theory = settings.reference_theory();
      const double vs     = std::sqrt(theory.T_tr / settings.physics.intruder_mass);
      return {{settings.initial.mean[0] / vs,
               settings.initial.mean[1] / vs,
               settings.initial.temperature / theory.T_tr}};
    }

    /// Where the moments are predicted to be after a time (scaled units).
    /// The mean relaxes as in the Langevin limit, e^{-t}. So does the
    /// variance, 1 + (var_0 - 1) e^{-2t}, except for the full collision
    /// operator (boltzmann), where it follows the Gaussian closure dT/dt =
    /// F(T) (kernels/gaussian_closure.h): the temperature there relaxes at
    /// 1.21 Gamma/M at M = 2, not 2, and the Langevin prediction made stage
    /// meshes for where P was not yet (the M = 2 hot start on 0.5 cells per
    /// thermal speed: 5 stages, 101 s; with the closure 3 stages, 38 s;
    /// docs/stability.md, "A mesh that follows the distribution"). For
    /// kramers-moyal from T0 = 50 at M = 5 the closure predicts the widths
    /// too (first stage: 7.389 thermal speeds predicted, 7.369 measured; the
    /// Langevin prediction's first stage ended at 4.86 where it predicted
    /// 7.39), but the transfers between its stages are worse (largest L2
    /// change of P 0.015 against 0.0049 since the stages choose their unknown
    /// on the P they start from; docs/stability.md, "The stage's weight"):
    /// kramers-moyal keeps the Langevin prediction. (From 2026-12-22 to
    /// 12-23 the code gave it the closure, against this comment.)
    class Prediction
    {
    public:
      explicit Prediction(const FeSettings &settings)
          : p(settings.physics), gas(settings.gas_state()), bath(settings.bath)
      {
        const auto &u     = p.gas_mean_velocity;
        closure           = settings.gas_model == "boltzmann" && u[0] == 0 && u[1] == 0;
        const auto theory = settings.reference_theory();
        T_ref             = theory.T_tr;
        tau               = theory.relaxation_time();
        if (closure)
          v_stationary = kernels::gaussian_closure(p, gas, bath, true).T_tr / T_ref;
      }

      Moments
      operator()(const Moments &now, const Moments &ref, const double dt) const
      {
        const double decay = std::exp(-dt);
        return {
            {ref[0] + (now[0] - ref[0]) * decay,
             ref[1] + (now[1] - ref[1]) * decay,
             closure ? variance(now[2], dt) : 1.0 + (now[2] - 1.0) * decay * decay}};
      }

    private:
      /// The closure's scaled variance after \p dt from \p v: classical RK4
      /// in steps of at most 0.01 relaxation times (the closure's rate at
      /// T0 = 50, M = 5 is about 5 per relaxation time), until the variance
      /// is within 1e-13 of the closure's root.
      double
      variance(double v, const double dt) const
      {
        const auto f = [&](const double x)
        {
          return kernels::gaussian_closure_rate_of_change(
                     p, gas, bath, true, std::max(x, 0.0) * T_ref) *
                 tau / T_ref;
        };
        const unsigned int n = std::max(1.0, std::ceil(dt / 0.01));
        const double       h = dt / n;
        for (unsigned int k = 0; k < n; ++k)
        {
          if (std::abs(v - v_stationary) <= 1e-13 * v_stationary)
            return v;
          const double k1 = f(v), k2 = f(v + 0.5 * h * k1), k3 = f(v + 0.5 * h * k2),
                       k4 = f(v + h * k3);
          v += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
        }
        return v;
      }

      kernels::PhysicalParameters p;
      kernels::GasState           gas;
      bool                        bath;
      bool                        closure      = false;
      double                      T_ref        = 1;
      double                      tau          = 1;
      double                      v_stationary = 1;
    };

    /// The longest stage (at most \p remaining) over which the predicted
    /// width changes by at most the ratio and the mean moves by at most the
    /// shift. Both conditions hold for all shorter stages (the width and the
    /// mean move monotonically), so bisection finds the edge.
    double
    stage_length(const Moments                   &now,
                 const Moments                   &ref,
                 const double                     remaining,
                 const AdaptiveEvolutionSettings &a,
                 const Prediction                &predict)
    {
      const auto fits = [&](const double dt)
      {
        const Moments end = predict(now, ref, dt);
        const double  s0 = std::sqrt(now[2]), s1 = std::sqrt(end[2]);
        const double  shift = std::hypot(end[0] - now[0], end[1] - now[1]);
        return s1 <= a.max_width_ratio * s0 && s0 <= a.max_narrowing_ratio * s1 &&
               shift <= a.max_mean_shift * std::min(s0, s1);
      };
      // Near the stationary state 'Unknown = auto' can take the Gaussian
      // ratio (exact discrete equilibrium, positive tails): when the rest of
      // the run fits one stage but only ends near it, start a last stage
      // where it gets near. The stage aims at the middle of the near region
      // (\p margin 0.5): where the true relaxation is slower than the
      // prediction (boltzmann at M = 2 under the Langevin prediction), a stage
      // that aims at the region's edge ends just outside it, and the next
      // ones aim again with ever shorter lengths (29 stages converging on the
      // width sqrt(1.1) at t = 2.57, 2026-12-22; docs/effect_boltzmann.md).
      const auto near = [&](const Moments &m, const double margin)
      {
        return std::hypot(m[0] - ref[0], m[1] - ref[1]) <= 0.5 * margin &&
               m[2] >= 1 - 0.3 * margin && m[2] <= 1 + 0.1 * margin;
      };
      if (fits(remaining))
      {
        const Moments end = predict(now, ref, remaining);
        if (near(now, 1) || !near(end, 1))
          return remaining;
        // The middle of the region if the run gets there, else its edge.
        const double margin = near(end, 0.5) ? 0.5 : 1.0;
        double       lo = 0, hi = remaining;
        for (unsigned int k = 0; k < 60; ++k)
        {
          const double mid                                 = 0.5 * (lo + hi);
          (near(predict(now, ref, mid), margin) ? hi : lo) = mid;
        }
        // Almost there (under 5% of the rest: the prediction lagging by a
        // little) or almost at the end: one stage to the end.
        return hi < 0.05 * remaining || hi >= 0.8 * remaining ? remaining : hi;
      }
      double lo = 0, hi = remaining;
      for (unsigned int k = 0; k < 60; ++k)
      {
        const double mid      = 0.5 * (lo + hi);
        (fits(mid) ? lo : hi) = mid;
      }
      // A last stage shorter than a fifth of this one is merged into it.
      return remaining - lo < 0.2 * lo ? remaining : lo;
    }

    /// Evaluates the scaled density w h of a problem at arbitrary scaled
    /// velocities. The meshes are tensor grids of axis-aligned rectangles
    /// (subdivided_hyper_rectangle), so the cell holding a point is found by
    /// two binary searches; outside the domain P = 0.
    class DensityEvaluator
    {
    public:
      DensityEvaluator(const FokkerPlanckProblem &problem, const Vector<double> &h_)
          : p(problem), h(h_), fe(problem.get_fe())
      {
        for (const auto &v :
             problem.get_dof_handler().get_triangulation().get_vertices())
        {
          xs.push_back(v[0]);
          ys.push_back(v[1]);
        }
        for (auto *axis : {&xs, &ys})
        {
          std::sort(axis->begin(), axis->end());
          axis->erase(std::unique(axis->begin(),
                                  axis->end(),
                                  [](const double a, const double b) {
                                    return std::abs(a - b) <= 1e-12 * (1 + std::abs(a));
                                  }),
                      axis->end());
        }
        const unsigned int nx = xs.size() - 1, ny = ys.size() - 1;
        const unsigned int n_local = fe.n_dofs_per_cell();
        dofs.resize(std::size_t(nx) * ny * n_local);
        std::vector<types::global_dof_index> local(n_local);
        for (const auto &cell : problem.get_dof_handler().active_cell_iterators())
        {
          const Point<2> c = cell->center();
          const auto     i = index(xs, c[0]), j = index(ys, c[1]);
          cell->get_dof_indices(local);
          std::copy(local.begin(),
                    local.end(),
                    dofs.begin() + (std::size_t(j) * nx + i) * n_local);
        }
      }

      double
      operator()(const Point<2> &v) const
      {
        if (v[0] < xs.front() || v[0] > xs.back() || v[1] < ys.front() ||
            v[1] > ys.back())
          return 0.0;
        const unsigned int i = index(xs, v[0]), j = index(ys, v[1]);
        const Point<2>     unit((v[0] - xs[i]) / (xs[i + 1] - xs[i]),
                            (v[1] - ys[j]) / (ys[j + 1] - ys[j]));
        const unsigned int n_local = fe.n_dofs_per_cell();
        const auto        *cell_dofs =
            dofs.data() + (std::size_t(j) * (xs.size() - 1) + i) * n_local;
        double value = 0;
        for (unsigned int k = 0; k < n_local; ++k)
          value += h(cell_dofs[k]) * fe.shape_value(k, unit);
        return p.weight_at(v) * value;
      }

    private:
      static unsigned int
      index(const std::vector<double> &axis, const double x)
      {
        const auto it = std::upper_bound(axis.begin(), axis.end(), x);
        const long k  = static_cast<long>(it - axis.begin()) - 1;
        return static_cast<unsigned int>(
            std::clamp(k, 0L, static_cast<long>(axis.size()) - 2));
      }

      const FokkerPlanckProblem           &p;
      const Vector<double>                &h;
      const FE_Q<2>                       &fe;
      std::vector<double>                  xs, ys;
      std::vector<types::global_dof_index> dofs;
    };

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

  bool
  far_from_stationary(const FeSettings &settings, const double max_static_ratio)
  {
    const auto &m = settings.mesh;
    if (!settings.starts_from_initial_condition ||
        settings.initial.type != "gaussian" || m.half_width > 0 ||
        m.core_half_width > 0)
      return false;
    if (scene_effect_properties(settings).has_jump_kernel)
      return false;
    const Moments ref = reference_moments(settings), start = initial_moments(settings);
    const double  s0 = std::sqrt(start[2]);
    const double  sigmas =
        m.core_sigmas > 0 ? std::min(m.core_sigmas, m.n_sigmas) : m.n_sigmas;
    const auto box = meshes::covering_box(
        {{{ref[0], ref[1], 1.0}}, {{start[0], start[1], s0}}}, sigmas);
    const double narrowest = std::min(1.0, s0);
    double       ratio     = 0;
    for (unsigned int d = 0; d < 2; ++d)
      ratio = std::max(ratio, (box[d][1] - box[d][0]) / (2 * sigmas * narrowest));
    return ratio > max_static_ratio;
  }

  AdaptiveEvolution
  evolve_adaptively(const FeSettings                &settings,
                    const AdaptiveEvolutionSettings &adaptive,
                    const std::vector<double>       &output_times,
                    const StageObserver             &observer,
                    const StagedStart               &start)
  {
    AssertThrow(settings.initial.type == "gaussian",
                ExcMessage("Mesh/Adapt in time = true needs Initial condition/Type = "
                           "gaussian (the first stage's mesh is designed from its "
                           "mean and temperature); set Adapt in time = false"));
    AssertThrow(settings.mesh.half_width == 0 && settings.mesh.core_half_width == 0,
                ExcMessage("Mesh/Adapt in time = true designs each stage's domain: "
                           "set Mesh/Domain half width = 0 and Mesh/Core half width = "
                           "0, or Adapt in time = false"));
    AdaptiveEvolution result;
    if (output_times.empty())
      return result;
    const Moments    ref = reference_moments(settings);
    const Prediction predict(settings);
    Moments          now      = initial_moments(settings);
    const double     t_end    = output_times.back();
    double           t        = 0;
    bool             resuming = start.resume != nullptr;
    if (resuming)
    {
      const auto &r = *start.resume;
      AssertThrow(!r.stages.empty() && start.resume_y != nullptr,
                  ExcMessage("the checkpoint holds no mesh stage; run the scene "
                             "afresh"));
      result.stages.assign(r.stages.begin(), r.stages.end() - 1);
      result.stats = r.completed;
      t            = r.stages.back().t_start;
    }
    // The previous stage (the transfer's source) and the stage of the last
    // output time observed (what an interrupted run reports).
    std::shared_ptr<const FokkerPlanckProblem> previous, observed;
    while (t < t_end)
    {
      // At a stage boundary an interruption stops before the next assembly.
      if (observed != nullptr && interrupt_requested())
      {
        result.interrupted = true;
        result.problem     = observed;
        return result;
      }
      EvolutionStage stage;
      if (resuming)
        stage = start.resume->stages.back();
      else if (start.replay != nullptr)
      {
        AssertThrow(result.stages.size() < start.replay->size(),
                    ExcMessage("internal: the replayed stages end before the run"));
        const auto &r = (*start.replay)[result.stages.size()];
        stage.t_start = r.t_start;
        stage.t_end   = r.t_end;
        stage.from    = r.from;
        stage.to      = r.to;
        stage.weight  = r.weight;
      }
      else
      {
        const double dt = stage_length(now, ref, t_end - t, adaptive, predict);
        double       t1 = t + dt;
        if (t_end - t1 <= 1e-12 * t_end)
          t1 = t_end;
        // A stage end within round-off of an output time is that output time.
        for (const double o : output_times)
          if (std::abs(o - t1) <= 1e-9 * std::max(1.0, o))
            t1 = o;
        stage.t_start = t;
        stage.t_end   = t1;
        stage.from    = now;
        stage.to      = predict(now, ref, t1 - t);
      }
      const double       t1   = stage.t_end;
      const auto        &from = stage.from, &to = stage.to;
      std::ostringstream label;
      label << "mesh stage " << result.stages.size() + 1
            << " (t = " << std::setprecision(3) << stage.t_start << " to " << t1
            << " relaxation times)";
      // The previous stage's P, which the transfer projects and whose tails
      // the choice of the unknown's weight looks at (MeshDesign::start_density).
      std::optional<DensityEvaluator> old_density;
      if (previous != nullptr && !resuming)
        old_density.emplace(*previous, result.state);
      MeshDesign design{{{{from[0], from[1], std::sqrt(from[2])}},
                         {{to[0], to[1], std::sqrt(to[2])}}},
                        from,
                        {},
                        stage.weight,
                        label.str()};
      if (old_density)
        design.start_density = [&old_density](const Point<2> &v)
        { return (*old_density)(v); };
      // A narrowing stage on the Gaussian ratio ends with h = P/w a Gaussian
      // of 1.29 times P's width (AdaptiveEvolutionSettings): Q4 on cells of
      // one thermal speed undershoots its tail to -5e-8 of max P, one degree
      // more holds -2e-9 (docs/stability.md, "Narrowing stages").
      // The unknown is asked first (FokkerPlanckProblem::unknown_on: the mesh
      // without its assembly), so that the stage is assembled once.
      FeSettings stage_settings = settings;
      if (to[2] < from[2] && adaptive.narrowing_degree_increase > 0 &&
          FokkerPlanckProblem::unknown_on(settings, design) == Unknown::gaussian_ratio)
        stage_settings.degree += adaptive.narrowing_degree_increase;
      const auto problem =
          std::make_shared<const FokkerPlanckProblem>(stage_settings, design);

      stage.n_dofs          = problem->n_dofs();
      stage.n_cells         = problem->n_cells();
      stage.degree          = problem->get_fe().degree;
      stage.weight          = problem->weight_choice();
      stage.start           = {{from[0], from[1], std::sqrt(from[2])}};
      stage.assembly_time_s = problem->assembly_time_s();
      Vector<double> h;
      if (resuming)
      {
        // The checkpoint's state is this stage's: the last one observed
        // until the run reaches its next output time.
        observed = problem;
        h        = *start.resume_y;
        AssertThrow(h.size() == problem->n_dofs(),
                    ExcMessage("the checkpoint does not fit this scene's mesh stage; "
                               "run the scene afresh"));
      }
      else if (previous == nullptr)
        h = problem->initial_condition();
      else
      {
        // L2 projection of P onto the new mesh, then the mass restored.
        h = problem->project_density(*old_density, problem->get_fe().degree + 2);
        const double old_mass = previous->discrete_mass(result.state);
        const double new_mass = problem->discrete_mass(h);
        const double old_norm =
            previous->l2_distance(result.state, [](const Point<2> &) { return 0.0; });
        stage.transfer_error       = problem->l2_distance(h, *old_density) / old_norm;
        stage.transfer_mass_defect = 1 - new_mass / old_mass;
        h *= old_mass / new_mass;
      }
      if (settings.progress)
        std::cerr << "granbath: " << label.str() << ": " << stage.n_dofs << " dofs (Q"
                  << stage.degree << "), width " << std::setprecision(4)
                  << std::sqrt(from[2]) << " thermal speeds at " << from[0] << ", "
                  << from[1] << ", unknown " << problem->unknown_description()
                  << std::endl;

      // This stage's output times after where it starts (or resumes), and
      // its end (which may not be one).
      const double        t0 = resuming ? start.resume->t : stage.t_start;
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

      // The absolute tolerance acts on P', whose peak is 1/var times the
      // stationary one: scale it with the stage's highest peak, so that it
      // asks the same accuracy relative to the distribution as at the
      // stationary state. Unscaled, a cold start (width 0.015) asked for
      // 1e-15 of its peak in the tails and stage 1 took ~600 steps; a hot
      // one (var 1e4) only 1e-7, and a2 carried its time error (docs/
      // stability.md, "Narrowing stages").
      TimeSteppingSettings time = problem->time_settings(settings.time);
      time.absolute_tolerance /= std::min(from[2], to[2]);
      IntegrationStart integration;
      // t = 0 is observed once, on the first stage of a fresh run.
      integration.observe_start = !resuming && previous == nullptr;
      if (resuming)
        integration.statistics = start.resume->stage;
      const TimeIntegrationStatistics before = result.stats;
      unsigned int                    call   = 0;
      TimeIntegrationStatistics       stats  = integration.statistics;
      if (!times.empty())
        stats = integrate_linear_system(
            problem->mass_matrix(),
            problem->discrete_operator(),
            time,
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
      now                 = {{d.mean_velocity[0] / u.velocity,
                              d.mean_velocity[1] / u.velocity,
                              d.T_tr / u.T_ref}};
      previous            = problem;
      result.state        = std::move(h);
      t                   = t1;
      resuming            = false;
    }
    result.problem = previous;
    return result;
  }

  ErrorEstimate
  estimate_staged_errors(const FeSettings          &settings,
                         const AdaptiveEvolution   &fine,
                         const Diagnostics         &d,
                         const std::vector<double> &output_times)
  {
    ErrorEstimate       estimate;
    const double        t_end = output_times.back();
    const StagedStart   replay{nullptr, nullptr, &fine.stages};
    const StageObserver none = [](const FokkerPlanckProblem &,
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
      const auto second        = evolve_adaptively(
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
      const double f =
          std::max(time_estimate_tolerance_factor,
                   time_estimate_min_tolerance / settings.time.relative_tolerance);
      tight.time.relative_tolerance *= f;
      tight.time.absolute_tolerance *= f;
      const auto second = evolve_adaptively(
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
} // namespace granbath
