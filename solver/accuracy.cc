#include "accuracy.h"

#include <solver/density_map.h>
#include <solver/spectrum.h>
#include <solver/time_integrator.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_values.h>

#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>

namespace granbath
{
  using dealii::Point;
  using dealii::Vector;

  QuantityErrors
  ErrorEstimate::total() const
  {
    return {space.error.T_tr + time.error.T_tr,
            space.error.a2 + time.error.a2,
            space.error.mean_velocity + time.error.mean_velocity,
            space.error.P_L1 + time.error.P_L1};
  }

  TimeSteppingSettings
  tightened_tolerances(const TimeSteppingSettings &time)
  {
    auto         tight = time;
    const double f     = std::max(time_estimate_tolerance_factor,
                              time_estimate_min_tolerance / time.relative_tolerance);
    tight.relative_tolerance *= f;
    tight.absolute_tolerance = std::max(
        time.absolute_tolerance * f,
        std::min(time.absolute_tolerance, time_estimate_min_absolute_tolerance));
    return tight;
  }

  template <int dim>
  Vector<double>
  final_state(const FokkerPlanckProblem<dim> &problem,
              const TimeSteppingSettings     &time,
              const bool                      stationary,
              const std::vector<double>      &output_times)
  {
    if (stationary)
    {
      const auto h = problem.stationary_solution();
      // A stationary solve has no partial answer: a signal during it ends
      // the estimate, whose caller keeps the run's own answer
      // (solver/scene_solve.h, estimate_failure).
      stop_if_interrupted("the error estimate's stationary solve");
      return h;
    }
    auto h = problem.initial_condition();
    integrate_linear_system(problem.mass_matrix(),
                            problem.discrete_operator(),
                            problem.time_settings(time),
                            problem.dof_weights(),
                            0.0,
                            output_times,
                            h,
                            [](double, const Vector<double> &, const auto &) {});
    return h;
  }

  QuantityErrors
  quantity_differences(const Diagnostics &a, const Diagnostics &b)
  {
    QuantityErrors e;
    e.T_tr = std::abs(a.T_tr - b.T_tr);
    e.a2   = std::abs(a.a2 - b.a2);
    std::vector<double> shift(a.mean_velocity.size());
    for (std::size_t i = 0; i < shift.size(); ++i)
      shift[i] = a.mean_velocity[i] - b.mean_velocity[i];
    e.mean_velocity = shift.size() == 2 ? std::hypot(shift[0], shift[1])
                                        : std::hypot(shift[0], shift[1], shift[2]);
    return e;
  }

  void
  scale_to_error(ErrorPart &part, const double factor)
  {
    part.factor              = factor;
    part.error.T_tr          = factor * part.difference.T_tr;
    part.error.a2            = factor * part.difference.a2;
    part.error.mean_velocity = factor * part.difference.mean_velocity;
    part.error.P_L1          = factor * part.difference.P_L1;
    part.estimated           = true;
  }

  template <int dim>
  double
  l1_distance(const FokkerPlanckProblem<dim> &a,
              const Vector<double>           &h_a,
              const FokkerPlanckProblem<dim> &b,
              const Vector<double>           &h_b)
  {
    const DensityEvaluator<dim> field_b(b, h_b);
    const dealii::QGauss<dim>   quadrature(a.get_fe().degree + 3);
    dealii::FEValues<dim>       fe_values(a.get_fe(),
                                    quadrature,
                                    dealii::update_values |
                                        dealii::update_quadrature_points |
                                        dealii::update_JxW_values);
    std::vector<double>         values(quadrature.size());
    double                      sum = 0;
    for (const auto &cell : a.get_dof_handler().active_cell_iterators())
    {
      fe_values.reinit(cell);
      fe_values.get_function_values(h_a, values);
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const Point<dim> &v = fe_values.quadrature_point(q);
        sum +=
            std::abs(a.weight_at(v) * values[q] - field_b.scaled(v)) * fe_values.JxW(q);
      }
    }
    return sum;
  }

  namespace
  {
    /// Where no exact transient is known, an evolution counts as relaxed
    /// only past this many e-foldings of its slowest mode, and no spectrum
    /// is computed below this scaled end time (a rate above
    /// relaxed_e_foldings / min_spectral_end_time = 2 is rare: the
    /// Langevin mode's is 1).
    constexpr double relaxed_e_foldings    = 50;
    constexpr double min_spectral_end_time = 25;
    /// The transient left at t_end is bounded by this many times
    /// ||P(0) - P_st||_1 e^{-rate t_end}: room for the growth a non-normal
    /// operator allows before its asymptotic decay. Past 50 e-foldings
    /// (e^{-50} = 2e-22) any allowance up to 1e10 stays far below every
    /// tolerance ARKODE accepts.
    constexpr double non_normal_allowance = 1e3;

    /// The relaxation rate of \p problem's slowest mode (scaled: -Re
    /// lambda_1, solver/spectrum.h), or 0 where ARPACK finds none.
    template <int dim>
    double
    slowest_rate(const FokkerPlanckProblem<dim> &problem)
    {
      try
      {
        for (const auto &lambda :
             slowest_modes(problem.mass_matrix(), problem.discrete_operator(), 3))
          if (std::abs(lambda) > 1e-6)
            return -lambda.real();
      }
      catch (const dealii::ExceptionBase &)
      {
        // No converged mode: the estimate replays the horizon instead.
      }
      return 0;
    }

  } // namespace

  template <int dim>
  Transient
  transient_at_end(const FokkerPlanckProblem<dim> &problem,
                   const double                    t_end,
                   const bool                      start_on_mesh)
  {
    const double exact = problem.exact_transient_l1_bound(t_end);
    if (std::isfinite(exact) || t_end < min_spectral_end_time)
      return {exact, "exact transient"};
    const double rate = slowest_rate(problem);
    if (!(rate * t_end >= relaxed_e_foldings))
      return {};
    // Two probability densities are at most 2 apart in L1: the bound where
    // the start does not fit on the mesh (a staged run's last stage).
    const double       start = start_on_mesh ? l1_distance(problem,
                                                     problem.initial_condition(),
                                                     problem,
                                                     problem.stationary_solution())
                                             : 2.0;
    std::ostringstream how;
    how << std::setprecision(3) << "transient by the slowest mode's rate " << rate
        << " over t_end = " << t_end << ", times " << non_normal_allowance;
    return {non_normal_allowance * start * std::exp(-rate * t_end), how.str()};
  }

  bool
  is_relaxed(const Transient &transient, const TimeSteppingSettings &time)
  {
    return transient.l1 <= time_estimate_tolerance_factor * time.relative_tolerance;
  }

  template <int dim>
  FeSettings
  enriched_settings(const FeSettings &settings, const FokkerPlanckProblem<dim> &problem)
  {
    // One degree higher on the same mesh, with the unknown the fine problem
    // resolved (its 'auto' choice looks at the mesh vertices).
    FeSettings enriched = settings;
    enriched.degree     = problem.get_fe().degree + 1;
    enriched.progress   = false;
    enriched.unknown =
        parse_choice(unknown_word(problem.unknown_kind()), FeSettings::unknown_words);
    return enriched;
  }

  template <int dim>
  ErrorEstimate
  relaxed_errors(
      const FeSettings                                                       &settings,
      const FokkerPlanckProblem<dim>                                         &problem,
      const std::function<std::shared_ptr<const FokkerPlanckProblem<dim>>()> &enrich,
      const Vector<double>                                                   &h,
      const Diagnostics                                                      &d,
      const double                                                            t_end,
      const Transient                                                        &transient,
      const std::string                                                      &mesh,
      const EstimateSettings                                                 &which)
  {
    ErrorEstimate estimate;
    estimate.relaxed                   = true;
    const Vector<double> h_st          = problem.stationary_solution();
    const Diagnostics    d_st          = problem.diagnostics(h_st, t_end);
    const auto           add_transient = [&](ErrorPart &part)
    {
      part.error.T_tr += transient.l1 * std::abs(d.T_tr);
      part.error.a2 += transient.l1;
      part.error.mean_velocity +=
          transient.l1 * std::sqrt(std::abs(d.T_tr) / settings.physics.intruder_mass);
      part.error.P_L1 += transient.l1;
    };
    if (which.space)
    {
      const Stopwatch stopwatch;
      const auto      second = enrich();
      const auto      h_s    = second->stationary_solution();
      auto           &part   = estimate.space;
      part.difference = quantity_differences(d_st, second->diagnostics(h_s, t_end));
      part.difference.P_L1 = l1_distance(*second, h_s, problem, h_st);
      part.n_dofs          = second->n_dofs();
      part.method = "second stationary solve with Discretization/Element degree = " +
                    std::to_string(second->get_fe().degree) + " on " + mesh +
                    " (the run ends relaxed)";
      scale_to_error(part, space_estimate_factor);
      part.cost_s = stopwatch.seconds();
    }
    if (which.time)
    {
      // The time integration's error is the distance of the integrated state
      // to the limit of the same discretisation, plus the remaining transient.
      const Stopwatch stopwatch;
      auto           &part = estimate.time;
      part.difference      = quantity_differences(d, d_st);
      part.difference.P_L1 = l1_distance(problem, h, problem, h_st);
      part.n_dofs          = problem.n_dofs();
      std::ostringstream m;
      m << "distance to the stationary solve of the same discretisation ("
        << transient.kind << " at t_end below " << transient.l1 << " in L1)";
      part.method = m.str();
      scale_to_error(part, time_estimate_factor);
      add_transient(part);
      part.cost_s = stopwatch.seconds();
    }
    return estimate;
  }

  template <int dim>
  ErrorEstimate
  estimate_errors(const FeSettings               &settings,
                  const FokkerPlanckProblem<dim> &problem,
                  const Vector<double>           &h,
                  const Diagnostics              &d,
                  const bool                      stationary,
                  const std::vector<double>      &output_times,
                  const EstimateSettings         &which)
  {
    const double t_end = stationary ? 0.0 : output_times.back();
    // An evolution whose transient has decayed below what the tighter
    // integration would resolve ends, up to that transient, at the
    // stationary state of its discretisation: both parts are then measured
    // on stationary solves instead of replaying the whole horizon (header).
    if (!stationary)
    {
      const Transient transient = transient_at_end(problem, t_end, true);
      if (is_relaxed(transient, settings.time))
        return relaxed_errors<dim>(
            settings,
            problem,
            [&]
            {
              return std::make_shared<const FokkerPlanckProblem<dim>>(
                  enriched_settings(settings, problem));
            },
            h,
            d,
            t_end,
            transient,
            "the same mesh",
            which);
    }
    ErrorEstimate estimate;
    if (which.space)
    {
      const Stopwatch                stopwatch;
      const FeSettings               enriched = enriched_settings(settings, problem);
      const FokkerPlanckProblem<dim> second(enriched);
      const auto h_s  = final_state(second, settings.time, stationary, output_times);
      auto      &part = estimate.space;
      part.difference = quantity_differences(d, second.diagnostics(h_s, t_end));
      part.difference.P_L1 = l1_distance(second, h_s, problem, h);
      part.n_dofs          = second.n_dofs();
      part.method          = "second solve with Discretization/Element degree = " +
                    std::to_string(enriched.degree) + " on the same mesh";
      scale_to_error(part, space_estimate_factor);
      part.cost_s = stopwatch.seconds();
    }
    if (which.time && !stationary)
    {
      // Same problem (assembly shared), the tolerances tighter.
      const Stopwatch stopwatch;
      const auto      tight = tightened_tolerances(settings.time);
      const auto      h_t   = final_state(problem, tight, false, output_times);
      auto           &part  = estimate.time;
      part.difference       = quantity_differences(d, problem.diagnostics(h_t, t_end));
      part.difference.P_L1  = l1_distance(problem, h, problem, h_t);
      part.n_dofs           = problem.n_dofs();
      std::ostringstream m;
      m << "second integration with Time stepping/Relative tolerance = "
        << tight.relative_tolerance
        << ", Absolute tolerance = " << tight.absolute_tolerance;
      part.method = m.str();
      scale_to_error(part, time_estimate_factor);
      part.cost_s = stopwatch.seconds();
    }
    return estimate;
  }

  QuantityErrors
  relative_errors(const QuantityErrors &e, const Diagnostics &d, const double M)
  {
    return {e.T_tr / std::abs(d.T_tr),
            e.a2,
            e.mean_velocity / std::sqrt(std::abs(d.T_tr) / M),
            e.P_L1};
  }

  Resolution
  next_resolution(const Resolution  &current,
                  const double       space_error,
                  const double       time_error,
                  const double       target,
                  const unsigned int max_degree)
  {
    Resolution   next = current;
    const double aim  = target / 4;
    if (space_error > target / 2)
    {
      if (current.degree < max_degree)
        next.degree = current.degree + 1;
      else
        next.cells_per_thermal_speed *= std::clamp(
            std::pow(space_error / aim, 1.0 / (current.degree + 1)), 1.5, 4.0);
    }
    if (time_error > target / 2)
    {
      const double factor = std::clamp(aim / time_error, 1e-4, 0.5);
      next.relative_tolerance *= factor;
      next.absolute_tolerance *= factor;
    }
    return next;
  }

  template Vector<double>
  final_state<2>(const FokkerPlanckProblem<2> &,
                 const TimeSteppingSettings &,
                 bool,
                 const std::vector<double> &);
  template double
  l1_distance<2>(const FokkerPlanckProblem<2> &,
                 const Vector<double> &,
                 const FokkerPlanckProblem<2> &,
                 const Vector<double> &);
  template Transient
  transient_at_end<2>(const FokkerPlanckProblem<2> &, double, bool);
  template FeSettings
  enriched_settings<2>(const FeSettings &, const FokkerPlanckProblem<2> &);
  template ErrorEstimate
  relaxed_errors<2>(
      const FeSettings &,
      const FokkerPlanckProblem<2> &,
      const std::function<std::shared_ptr<const FokkerPlanckProblem<2>>()> &,
      const Vector<double> &,
      const Diagnostics &,
      double,
      const Transient &,
      const std::string &,
      const EstimateSettings &);
  template ErrorEstimate
  estimate_errors<2>(const FeSettings &,
                     const FokkerPlanckProblem<2> &,
                     const Vector<double> &,
                     const Diagnostics &,
                     bool,
                     const std::vector<double> &,
                     const EstimateSettings &);
  template Vector<double>
  final_state<3>(const FokkerPlanckProblem<3> &,
                 const TimeSteppingSettings &,
                 bool,
                 const std::vector<double> &);
  template double
  l1_distance<3>(const FokkerPlanckProblem<3> &,
                 const Vector<double> &,
                 const FokkerPlanckProblem<3> &,
                 const Vector<double> &);
  template Transient
  transient_at_end<3>(const FokkerPlanckProblem<3> &, double, bool);
  template FeSettings
  enriched_settings<3>(const FeSettings &, const FokkerPlanckProblem<3> &);
  template ErrorEstimate
  relaxed_errors<3>(
      const FeSettings &,
      const FokkerPlanckProblem<3> &,
      const std::function<std::shared_ptr<const FokkerPlanckProblem<3>>()> &,
      const Vector<double> &,
      const Diagnostics &,
      double,
      const Transient &,
      const std::string &,
      const EstimateSettings &);
  template ErrorEstimate
  estimate_errors<3>(const FeSettings &,
                     const FokkerPlanckProblem<3> &,
                     const Vector<double> &,
                     const Diagnostics &,
                     bool,
                     const std::vector<double> &,
                     const EstimateSettings &);
} // namespace granbath
