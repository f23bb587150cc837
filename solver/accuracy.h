#pragma once
// Discretisation error estimates of an FE answer and the refinement towards
// a target accuracy (docs/accuracy.md, "Error estimates", "Target accuracy").
//
// Space: a second solve one element degree higher on the same mesh (same
// domain, cells and unknown), and  e_p = 2 |Q_p - Q_{p+1}|,  which bounds the
// error e_p whenever e_{p+1} <= e_p / 2 (saturation) and is at most 3 e_p
// then. A coarser mesh with Richardson extrapolation is cheaper but fails for
// the moments: T_tr and a2 converge at observed orders between 3 and 15 on
// the meshes users run (docs/accuracy.md), so no fixed order bounds them.
// Time (evolve only): a second integration on the same problem (the
// assembly is shared) with both ARKODE tolerances divided by 100 (the
// relative one not below 1e-13, the absolute one not below 1e-12 unless the
// run's own is), and e_tol = 2 |Q_tol - Q_{tol/100}|, which bounds e_tol
// whenever the tighter run is at least twice as accurate, and is at most
// 3 e_tol then. Below an absolute tolerance of about 1e-12 on P' the error
// test sees the round-off of the stage solves once the steps reach the
// stationary state's Maximum step, and no step passes (ARKODE status -3;
// measured on a 1e4-relaxation-time evolve at M = 100: 1e-13 and 1e-14
// failed, docs/accuracy.md "Long horizons"); there the tighter run keeps
// the run's absolute tolerance and measures the error the relative one
// governs.
// Long horizons: when the exact transient at t_end (an Ornstein-Uhlenbeck
// scene from a Gaussian start) is below 1/100 of the relative tolerance in
// L1, the run has relaxed to the stationary state of its discretisation,
// and the parts are measured on stationary solves instead of replays of the
// whole horizon: space, 2 |Q_st,p - Q_st,p+1|; time, 2 |Q(t_end) - Q_st,p|
// (what the integration left of the discrete limit), each plus the
// transient's bound. Where no exact transient is known the slowest mode's
// rate r (solver/spectrum.h) stands in for it past 50 e-foldings
// (r t_end >= 50), with the transient bounded by 1e3 ||P(0) - P_st||_1
// e^{-r t_end} (docs/accuracy.md, "Long horizons").
// A looser second run would be cheaper, but ARKODE's global error is not
// monotone in the tolerance at a few steps per relaxation time (measured:
// rtol 1e-5 gave a larger error than 1e-4), so a looser run can agree with
// the fine one by accident.
// The answer stays the fine solve's; the second solves only measure it.

#include <solver/fokker_planck.h>
#include <solver/time_integrator.h>

#include <deal.II/lac/vector.h>

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace granbath
{
  /// One error (or difference) per estimated quantity: T_tr, a2 and |<V>|
  /// in physical units, P as the L1 norm of the difference of two densities
  /// (dimensionless: P has unit L1 norm).
  struct QuantityErrors
  {
    double T_tr          = 0;
    double a2            = 0;
    double mean_velocity = 0;
    double P_L1          = 0;
  };

  /// The space or time part of an estimate.
  struct ErrorPart
  {
    bool           estimated = false;
    std::string    method;     ///< what the second solve was, in words
    QuantityErrors error;      ///< the estimate of the fine answer's error
    QuantityErrors difference; ///< |Q_fine - Q_second|, what it is built from
    double         factor = 0; ///< error = factor * difference
    unsigned int   n_dofs = 0; ///< of the second solve
    double         cost_s = 0; ///< wall time of the second solve (assembly included)
  };

  struct ErrorEstimate
  {
    ErrorPart space, time;
    /// An evolution found relaxed (both parts measured on stationary solves,
    /// each plus the transient's bound): the estimate then also bounds the
    /// distance of the answer to the exact stationary state; otherwise only
    /// to the exact state at t_end (docs/accuracy.md, "Long horizons").
    bool relaxed = false;
    /// space + time (each part bounds its own error; the sum bounds both).
    QuantityErrors
    total() const;
    double
    cost_s() const
    {
      return space.cost_s + time.cost_s;
    }
  };

  /// Which parts to estimate.
  struct EstimateSettings
  {
    bool space = true;
    bool time  = true; ///< evolve only; a stationary solve has no time error
  };

  /// error = factor * |Q - Q_second| of the space part (one degree higher:
  /// saturation e_{p+1} <= e_p/2) and of the time part (tolerances 100 times
  /// tighter: e_{tol/100} <= e_tol/2).
  constexpr double space_estimate_factor = 2;
  constexpr double time_estimate_factor  = 2;

  /// Tolerance ratio of the time estimate's second integration, and the
  /// smallest relative tolerance it uses (ARKODE refuses less than about
  /// 100 roundoffs).
  constexpr double time_estimate_tolerance_factor = 0.01;
  constexpr double time_estimate_min_tolerance    = 1e-13;
  /// The smallest absolute tolerance the time estimate's second integration
  /// tightens to (the round-off floor of the stage solves on P', above).
  constexpr double time_estimate_min_absolute_tolerance = min_absolute_tolerance;

  /// The time estimate's second integration: both tolerances times
  /// time_estimate_tolerance_factor, the relative one not below
  /// time_estimate_min_tolerance, the absolute one not below
  /// time_estimate_min_absolute_tolerance unless \p time's own is.
  TimeSteppingSettings
  tightened_tolerances(const TimeSteppingSettings &time);

  /// The state at the end of the run: the stationary solution, or \p problem's
  /// initial condition integrated with \p time through \p output_times (scaled).
  template <int dim>
  dealii::Vector<double>
  final_state(const FokkerPlanckProblem<dim> &problem,
              const TimeSteppingSettings     &time,
              bool                            stationary,
              const std::vector<double>      &output_times);

  /// |Q_a - Q_b| of T_tr, a2 and |<V>| (P_L1 left 0: it needs the meshes).
  QuantityErrors
  quantity_differences(const Diagnostics &a, const Diagnostics &b);

  /// error = \p factor * difference for every quantity of \p part, which is
  /// then estimated.
  void
  scale_to_error(ErrorPart &part, double factor);

  /// || P_a - P_b ||_1 of the densities of \p h_a on \p a and \p h_b on \p b
  /// (the same scene on two meshes: same scaled units), by a's quadrature
  /// (Gauss, degree + 3 points per direction); P_b = 0 outside b's domain.
  template <int dim>
  double
  l1_distance(const FokkerPlanckProblem<dim> &a,
              const dealii::Vector<double>   &h_a,
              const FokkerPlanckProblem<dim> &b,
              const dealii::Vector<double>   &h_b);

  /// What is left at t_end of an evolution's transient, as an L1 distance
  /// to the stationary state, and how that was found: the exact
  /// Ornstein-Uhlenbeck bound, else (t_end >= 25) 1e3 ||P(0) - P_st||_1
  /// e^{-r t_end} past 50 e-foldings of the slowest mode's rate r, else
  /// infinity. \p start_on_mesh false: the start is not resolved on the
  /// problem's mesh (a staged run's last stage) and ||P(0) - P_st||_1 is
  /// bounded by 2.
  struct Transient
  {
    double      l1 = std::numeric_limits<double>::infinity();
    std::string kind;
  };
  template <int dim>
  Transient
  transient_at_end(const FokkerPlanckProblem<dim> &problem,
                   double                          t_end,
                   bool                            start_on_mesh);

  /// Whether an evolution with \p transient left at t_end has relaxed to
  /// the stationary state of its discretisation: the transient is below
  /// what the tighter integration of the time estimate would resolve.
  bool
  is_relaxed(const Transient &transient, const TimeSteppingSettings &time);

  /// \p settings one Element degree above \p problem's, with the unknown it
  /// resolved: the space estimate's second problem on the same mesh.
  template <int dim>
  FeSettings
  enriched_settings(const FeSettings               &settings,
                    const FokkerPlanckProblem<dim> &problem);

  /// The estimate of a relaxed evolution ending at \p h (diagnostics \p d)
  /// on \p problem, on stationary solves: space 2 |Q_st,p - Q_st,p+1| with
  /// the problem \p enrich builds (one degree higher on the same mesh,
  /// named \p mesh in the method), time 2 |Q(t_end) - Q_st,p|, each plus the
  /// transient's bound.
  template <int dim>
  ErrorEstimate
  relaxed_errors(
      const FeSettings                                                       &settings,
      const FokkerPlanckProblem<dim>                                         &problem,
      const std::function<std::shared_ptr<const FokkerPlanckProblem<dim>>()> &enrich,
      const dealii::Vector<double>                                           &h,
      const Diagnostics                                                      &d,
      double                                                                  t_end,
      const Transient                                                        &transient,
      const std::string                                                      &mesh,
      const EstimateSettings                                                 &which);

  /// The error estimate of the answer \p h (diagnostics \p d, at the last of
  /// \p output_times for an evolution) of \p problem, built from \p settings.
  template <int dim>
  ErrorEstimate
  estimate_errors(const FeSettings               &settings,
                  const FokkerPlanckProblem<dim> &problem,
                  const dealii::Vector<double>   &h,
                  const Diagnostics              &d,
                  bool                            stationary,
                  const std::vector<double>      &output_times,
                  const EstimateSettings         &which);

  /// The relative errors the target accuracy compares: T_tr_error / T_tr,
  /// a2_error (a2 is itself relative), mean_velocity_error / sqrt(T_tr/M),
  /// P_L1_error (P has unit L1 norm).
  QuantityErrors
  relative_errors(const QuantityErrors &errors, const Diagnostics &d, double M);

  /// A resolution of an FE run.
  struct Resolution
  {
    double       cells_per_thermal_speed;
    unsigned int degree;
    double       relative_tolerance;
    double       absolute_tolerance;
  };

  /// The next resolution towards relative error \p target for the
  /// quantities wanted, from the estimate's \p space and \p time relative
  /// errors (largest over the wanted quantities) at \p current. A part above
  /// half the target is refined by the factor its model predicts for
  /// target/4: space, one degree more while below \p max_degree (the
  /// solutions are smooth: p converges fastest), then h, the cells per
  /// thermal speed times (e/(target/4))^(1/(p+1)) (the L2/L1 order of Q_p),
  /// between 1.5 and 4; time, both tolerances times (target/4)/e (error
  /// proportional to the tolerance), between 1e-4 and 0.5.
  Resolution
  next_resolution(const Resolution &current,
                  double            space_error,
                  double            time_error,
                  double            target,
                  unsigned int      max_degree);
} // namespace granbath
