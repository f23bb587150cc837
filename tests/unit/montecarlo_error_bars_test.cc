// Honest error bars: 50 small independent runs (different seeds) of a case with
// an exactly known answer. If the reported standard errors are right, then
// X = sum_i ((T_i - T_exact)/s_i)^2 is a sum of 50 squared Student-t variables with
// n_batches - 1 = 19 degrees of freedom (each s_i is itself estimated from 20
// batches; E t^2 = 19/17). The test builds the 99% range of X/30 by simulating
// that null distribution (1e5 draws of 50 t_19 variables) and requires X/50
// inside it (about [0.55, 1.9]). Reported errors too small by a factor 1.3, or too
// large by a factor 1.45, put the expected X/50 outside that range; naive
// per-sample errors, which ignore the correlation of successive samples, are too
// small by a factor ~2.
//
// Cases: elastic gas with the bath at M = 100 (T_tr = T_b exactly; samples every
// 0.25 relaxation times are strongly correlated, so naive per-sample errors would
// be ~2x too small); the bath alone at M = 10 for D_tr = T_b/gamma_b, whose error
// is a jackknife over the batches of a fitted integral.
#include "monte_carlo/monte_carlo.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  constexpr int n_runs = 50;

  /// 0.5% and 99.5% quantiles of (1/n) sum of n squared t_nu variables.
  std::pair<double, double>
  null_range(const int n, const int nu)
  {
    std::mt19937                          engine(12345);
    std::normal_distribution<double>      normal;
    std::chi_squared_distribution<double> chi2(nu);
    std::vector<double>                   x(100000);
    for (double &v : x)
    {
      double s = 0;
      for (int i = 0; i < n; ++i)
      {
        const double t = normal(engine) / std::sqrt(chi2(engine) / nu);
        s += t * t;
      }
      v = s / n;
    }
    std::sort(x.begin(), x.end());
    return {x[x.size() / 200], x[x.size() - x.size() / 200]};
  }

  template <class Run>
  void
  check(const char *name, Run run, const double exact)
  {
    double x2 = 0, naive = 0, mean_error = 0;
    for (int i = 0; i < n_runs; ++i)
    {
      const Estimate e = run(1000 + i);
      const double   z = (e.value - exact) / e.error;
      x2 += z * z;
      mean_error += e.error / n_runs;
      naive += (e.value - exact) * (e.value - exact) / n_runs;
    }
    const auto [lo, hi] = null_range(n_runs, 19);
    std::cout << name << ": chi^2/n = " << x2 / n_runs << ", 99% range [" << lo << ", "
              << hi << "]; rms deviation " << std::sqrt(naive)
              << " vs mean reported error " << mean_error << "\n";
    EXPECT_GT(x2 / n_runs, lo);
    EXPECT_LT(x2 / n_runs, hi);
  }
} // namespace

TEST(MonteCarloErrorBars, TemperatureScatterMatchesReportedError)
{
  kernels::PhysicalParameters p;
  p.restitution = 1.0; // T_tr = T_b exactly
  check(
      "T_tr, M = 100, alpha = 1",
      [&](const std::uint64_t seed)
      {
        Settings s;
        s.n_walkers                    = 200;
        s.seed                         = seed;
        s.n_threads                    = 2;
        s.burn_in_relaxation_times     = 10;
        s.measurement_relaxation_times = 60;
        s.evaluate_jump_moments        = false;
        s.progress                     = false;
        return run_monte_carlo(p, true, true, s).T_tr;
      },
      p.bath_temperature);
}

TEST(MonteCarloErrorBars, DiffusionScatterMatchesReportedError)
{
  kernels::PhysicalParameters p;
  p.intruder_mass  = 10.0;
  const double tau = p.intruder_mass / p.bath_drag;
  check(
      "D_tr, bath only, M = 10",
      [&](const std::uint64_t seed)
      {
        Settings s;
        s.n_walkers                    = 400;
        s.seed                         = seed;
        s.n_threads                    = 2;
        s.burn_in_relaxation_times     = 0;
        s.measurement_relaxation_times = 100;
        s.sample_interval              = 0.2 * tau;
        s.progress                     = false;
        return run_monte_carlo(p, true, false, s).D_tr;
      },
      p.bath_temperature / p.bath_drag);
}
