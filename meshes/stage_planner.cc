#include <meshes/stage_planner.h>

#include <kernels/gaussian_closure.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>

namespace granbath::meshes
{
  MomentPrediction::MomentPrediction(const kernels::PhysicalParameters &physics_,
                                     const kernels::GasState           &gas_,
                                     const bool                         bath_,
                                     const double                       T_ref_,
                                     const double                       relaxation_time,
                                     const bool                         by_closure_)
      : physics(physics_), gas(gas_), bath(bath_), by_closure(by_closure_),
        T_ref(T_ref_), tau(relaxation_time)
  {
    if (by_closure)
      v_stationary = kernels::gaussian_closure(physics, gas, bath, true).T_tr / T_ref;
  }

  template <std::size_t n>
  std::array<double, n>
  MomentPrediction::operator()(const std::array<double, n> &now,
                               const std::array<double, n> &stationary,
                               const double                 dt) const
  {
    constexpr unsigned int dim   = n - 1;
    const double           decay = std::exp(-dt);
    Moments<dim>           end;
    for (unsigned int d = 0; d < dim; ++d)
      end[d] = stationary[d] + (now[d] - stationary[d]) * decay;
    end[dim] = by_closure ? closure_variance(now[dim], dt)
                          : 1.0 + (now[dim] - 1.0) * decay * decay;
    return end;
  }

  double
  MomentPrediction::closure_variance(double v, const double dt) const
  {
    // Classical RK4 in steps of at most 0.01 relaxation times (the closure's
    // rate at T0 = 50, M = 5 is about 5 per relaxation time), until the
    // variance is within 1e-13 of the closure's root.
    const auto f = [&](const double x)
    {
      return kernels::gaussian_closure_rate_of_change(
                 physics, gas, bath, true, std::max(x, 0.0) * T_ref) *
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

  namespace
  {
    /// Bisection (60 halvings) of [\p lo, \p hi] for the edge of a
    /// predicate that holds up to some point and fails beyond it: {the last
    /// point found where it holds, the first where it fails}.
    /// |a - b| over the means of two moment tuples.
    template <int dim>
    double
    mean_distance(const Moments<dim> &a, const Moments<dim> &b)
    {
      if constexpr (dim == 2)
        return std::hypot(a[0] - b[0], a[1] - b[1]);
      else
        return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    }

    template <typename Predicate>
    std::pair<double, double>
    bisect_edge(double lo, double hi, const Predicate &holds)
    {
      for (unsigned int k = 0; k < 60; ++k)
      {
        const double mid       = 0.5 * (lo + hi);
        (holds(mid) ? lo : hi) = mid;
      }
      return {lo, hi};
    }
  } // namespace

  template <std::size_t n>
  double
  stage_length(const std::array<double, n> &now,
               const std::array<double, n> &stationary,
               const double                 remaining,
               const StageLimits           &a,
               const MomentPrediction      &predict)
  {
    constexpr unsigned int dim = n - 1;
    // Both conditions hold for all shorter stages (the width and the mean
    // move monotonically), so bisection finds the edge.
    const auto fits = [&](const double dt)
    {
      const Moments<dim> end = predict(now, stationary, dt);
      const double       s0 = std::sqrt(now[dim]), s1 = std::sqrt(end[dim]);
      const double       shift = mean_distance<dim>(end, now);
      return s1 <= a.max_width_ratio * s0 && s0 <= a.max_narrowing_ratio * s1 &&
             shift <= a.max_mean_shift * std::min(s0, s1);
    };
    // Near the stationary state 'Unknown = auto' can take the Gaussian
    // ratio (exact discrete equilibrium, positive tails): when the rest of
    // the run fits one stage but only ends near it, start a last stage
    // where it gets near. The stage aims at the middle of the near region
    // (\p margin 0.5): where the true relaxation is slower than the
    // prediction, a stage that aims at the region's edge ends just outside
    // it, and the next ones aim again with ever shorter lengths (a Zeno
    // sequence; docs/effect_boltzmann.md).
    const auto near = [&](const Moments<dim> &m, const double margin)
    {
      return mean_distance<dim>(m, stationary) <= 0.5 * margin &&
             m[dim] >= 1 - 0.3 * margin && m[dim] <= 1 + 0.1 * margin;
    };
    if (fits(remaining))
    {
      const Moments<dim> end = predict(now, stationary, remaining);
      if (near(now, 1) || !near(end, 1))
        return remaining;
      // The middle of the region if the run gets there, else its edge.
      const double margin = near(end, 0.5) ? 0.5 : 1.0;
      const double hi     = bisect_edge(0,
                                    remaining,
                                    [&](const double t) {
                                      return !near(predict(now, stationary, t), margin);
                                    })
                            .second;
      // Almost there (under 5% of the rest: the prediction lagging by a
      // little) or almost at the end: one stage to the end.
      return hi < 0.05 * remaining || hi >= 0.8 * remaining ? remaining : hi;
    }
    const double lo = bisect_edge(0, remaining, fits).first;
    // A last stage shorter than a fifth of this one is merged into it.
    return remaining - lo < 0.2 * lo ? remaining : lo;
  }

  template Moments<2>
  MomentPrediction::operator()(const Moments<2> &, const Moments<2> &, double) const;
  template double
  stage_length(const Moments<2> &,
               const Moments<2> &,
               double,
               const StageLimits &,
               const MomentPrediction &);
  template Moments<3>
  MomentPrediction::operator()(const Moments<3> &, const Moments<3> &, double) const;
  template double
  stage_length(const Moments<3> &,
               const Moments<3> &,
               double,
               const StageLimits &,
               const MomentPrediction &);
} // namespace granbath::meshes
