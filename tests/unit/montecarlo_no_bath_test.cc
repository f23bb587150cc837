// Intruder without a bath, gas collisions only (alpha = 0.8; the gas itself is
// still at the bath-driven T_g). The master equation's stationary state is then
// exactly Maxwellian with T_tr = (1+alpha) M T_g/(2M + (1-alpha) m) for any M
// (the effective-mass argument, docs/physics.md), so a2 = 0. At M = m = 1 this is
// (1+alpha)/(3-alpha) T_g = 0.3876, 9% below the Langevin T_g' = (1+alpha)T_g/2: the
// test also requires the measurement to exclude the Langevin value, i.e. to see
// the finite-mass physics of the exact jump factor.
//
// With a gas mean velocity u the problem is Galilean invariant: the intruder's
// distribution is the same Maxwellian centred at u (mean = u exactly).
//
// The same holds for hard spheres (d = 3): the effective-mass argument does not
// depend on the dimension, so T_tr is the same formula with the 3D T_g; a2 is
// then <V^4>/((5/3)<V^2>^2) - 1 = 0. Checked at M = 2, at a light M = 0.3 (an
// intruder lighter than the grains: k = 1.38) and with a drifting gas.
//
// Error bars: the engine's (20 batches); relative precision of T_tr ~ 6e-4.
#include "monte_carlo/monte_carlo.h"

#include <kernels/gas.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  double
  z_score(const Estimate &e, const double expected)
  {
    return (e.value - expected) / e.error;
  }

  Settings
  settings(const std::uint64_t seed)
  {
    Settings s;
    s.n_walkers                    = 4000;
    s.seed                         = seed;
    s.n_threads                    = 2;
    s.burn_in_relaxation_times     = 20;
    s.measurement_relaxation_times = 400;
    s.sample_interval              = 0;
    s.evaluate_jump_moments        = false;
    s.progress                     = false;
    return s;
  }

  double
  exact_temperature(const kernels::PhysicalParameters &p)
  {
    const double T_g = kernels::gas_state(p).T_g;
    const double M = p.intruder_mass, m = p.gas_mass, alpha = p.restitution;
    return (1 + alpha) * M * T_g / (2 * M + (1 - alpha) * m);
  }

  void
  check(const kernels::PhysicalParameters &p, const Result &r)
  {
    const double T_exact    = exact_temperature(p);
    const double T_langevin = 0.5 * (1 + p.restitution) * kernels::gas_state(p).T_g;
    std::cout << "M = " << p.intruder_mass << ": T_tr = " << r.T_tr.value << " +- "
              << r.T_tr.error << ", exact " << T_exact << " (z "
              << z_score(r.T_tr, T_exact) << "), Langevin " << T_langevin << " (z "
              << z_score(r.T_tr, T_langevin) << "); a2 = " << r.a2.value << " +- "
              << r.a2.error << "; mean (" << r.mean_velocity[0].value << ", "
              << r.mean_velocity[1].value
              << (p.dimension == 3 ? ", " + std::to_string(r.mean_velocity[2].value)
                                   : std::string())
              << ") +- " << r.mean_velocity[0].error << "; d = " << r.dimension << ", "
              << r.collisions << " collisions, " << r.wall_seconds << " s\n";
    EXPECT_LT(std::abs(z_score(r.T_tr, T_exact)), 4.0);
    EXPECT_LT(std::abs(z_score(r.a2, 0.0)), 4.0);
    EXPECT_GT(std::abs(z_score(r.T_tr, T_langevin)), 10.0);
    EXPECT_EQ(r.dimension, p.dimension);
    for (unsigned int d = 0; d < p.dimension; ++d)
      EXPECT_LT(std::abs(z_score(r.mean_velocity[d], p.gas_mean_velocity[d])), 4.0);
    EXPECT_EQ(r.bound_violations, 0u);
  }
} // namespace

TEST(MonteCarloNoBath, EqualMassIsMaxwellianAtEffectiveMassTemperature)
{
  kernels::PhysicalParameters p;
  p.intruder_mass = 1.0;
  const Result r  = run_monte_carlo(p, false, true, settings(11));
  EXPECT_FALSE(r.centred);
  check(p, r);
}

TEST(MonteCarloNoBath, TwiceTheGasMass)
{
  kernels::PhysicalParameters p;
  p.intruder_mass = 2.0;
  check(p, run_monte_carlo(p, false, true, settings(12)));
}

TEST(MonteCarloNoBath, DriftingGasIsGalileanInvariant)
{
  kernels::PhysicalParameters p;
  p.intruder_mass     = 2.0;
  p.gas_mean_velocity = {{0.3, -0.2}};
  const Result r      = run_monte_carlo(p, false, true, settings(13));
  EXPECT_TRUE(r.centred); // moments about the sample mean
  check(p, r);
}

TEST(MonteCarloNoBath, SpheresTwiceTheGasMass)
{
  kernels::PhysicalParameters p;
  p.dimension     = 3;
  p.intruder_mass = 2.0;
  check(p, run_monte_carlo(p, false, true, settings(14)));
}

TEST(MonteCarloNoBath, SpheresLightIntruder)
{
  kernels::PhysicalParameters p;
  p.dimension     = 3;
  p.intruder_mass = 0.3;
  check(p, run_monte_carlo(p, false, true, settings(15)));
}

TEST(MonteCarloNoBath, SpheresDriftingGasIsGalileanInvariant)
{
  kernels::PhysicalParameters p;
  p.dimension         = 3;
  p.intruder_mass     = 2.0;
  p.gas_mean_velocity = {{0.3, -0.2, 0.1}};
  const Result r      = run_monte_carlo(p, false, true, settings(16));
  EXPECT_TRUE(r.centred);
  check(p, r);
}
