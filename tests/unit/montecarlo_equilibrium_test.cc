// Elastic gas (alpha = 1) with the bath: T_g = T_b and the master equation's
// stationary state is the Maxwellian at T_b for any intruder mass (detailed
// balance with the exact jump factor k = 2m/(M+m)). So T_tr = T_b and a2 = 0
// exactly; we require both within 4 standard errors, at M = 2 (k = 0.67: a wrong
// k, e.g. the large-mass 2 eps^2, would heat or cool the intruder by tens of
// percent) and at the paper's M = 100.
//
// The same holds for hard spheres (d = 3), checked at M = 2.
//
// Error bars are those the engine reports (scatter of 20 independent batches of
// walkers); the test prints them. Expected relative precision of T_tr: ~1e-3.
#include "monte_carlo/monte_carlo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  double
  z_score(const Estimate &e, const double expected)
  {
    return (e.value - expected) / e.error;
  }

  Result
  run_elastic(const double        M,
              const std::uint64_t n_walkers,
              const double        relaxation_times,
              const unsigned int  dimension = 2)
  {
    kernels::PhysicalParameters p;
    p.dimension     = dimension;
    p.intruder_mass = M;
    p.restitution   = 1.0;
    Settings s;
    s.n_walkers                    = n_walkers;
    s.seed                         = 2024;
    s.n_threads                    = 2;
    s.burn_in_relaxation_times     = 10;
    s.measurement_relaxation_times = relaxation_times;
    s.sample_interval              = 0; // automatic: 0.25 relaxation times
    s.evaluate_jump_moments        = false;
    s.progress                     = false;
    return run_monte_carlo(p, true, true, s);
  }

  void
  check_equilibrium(const Result &r, const double M)
  {
    std::cout << "M = " << M << ": T_tr = " << r.T_tr.value << " +- " << r.T_tr.error
              << " (z " << z_score(r.T_tr, 1.0) << "), a2 = " << r.a2.value << " +- "
              << r.a2.error << ", collisions " << r.collisions << ", violations "
              << r.bound_violations << ", " << r.wall_seconds << " s\n";
    EXPECT_LT(std::abs(z_score(r.T_tr, 1.0)), 4.0);
    EXPECT_LT(std::abs(z_score(r.a2, 0.0)), 4.0);
    // The error bars must be small enough to mean something.
    EXPECT_LT(r.T_tr.error, 3e-3);
    EXPECT_LT(r.a2.error, 6e-3);
    EXPECT_EQ(r.bound_violations, 0u);
    // The mean velocity is zero by symmetry.
    for (unsigned int d = 0; d < r.dimension; ++d)
      EXPECT_LT(std::abs(r.mean_velocity[d].value) / r.mean_velocity[d].error, 4.0);
  }
} // namespace

TEST(MonteCarloEquilibrium, ElasticGasWithBathLightIntruder)
{
  check_equilibrium(run_elastic(2.0, 4000, 200), 2.0);
}

TEST(MonteCarloEquilibrium, ElasticGasWithBathHeavyIntruder)
{
  check_equilibrium(run_elastic(100.0, 2000, 200), 100.0);
}

TEST(MonteCarloEquilibrium, ElasticGasWithBathSpheres)
{
  const Result r = run_elastic(2.0, 4000, 200, 3);
  EXPECT_EQ(r.dimension, 3u);
  check_equilibrium(r, 2.0);
}
