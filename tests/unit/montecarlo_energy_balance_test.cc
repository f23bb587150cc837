// Stationarity identities of the master equation (d = 2 and 3), measured on the walkers
// and evaluated with the kernels' exact jump moments at the sampled velocities:
//  - energy balance (docs/physics.md): 2<V.D1> + 2<tr D2> - 2(gamma_b/M)<|V|^2>
//    + 2 d gamma_b T_b/M^2 = 0 (bath terms only with the bath);
//  - jump second moment: <|Delta V|^2> per unit time = 2 <tr D2(V)>;
//  - collision rate: accepted collisions per unit time = <r(V)>.
// Each must vanish within 4 standard errors. They tie the sampler, the bath
// transition and the kernels together at a light mass where P(V) is far from
// the Langevin Gaussian (M = 2 with the bath; M = 1, alpha = 0.5 without), so a
// wrong jump factor, a biased direction sampler or a wrong OU step would show.
// The error bars are required to be a small fraction of the individual terms
// (~1e-3 of 2<tr D2>), so "zero" is a sharp statement.
#include "monte_carlo/monte_carlo.h"

#include <kernels/gas.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  double
  z_score(const Estimate &e)
  {
    return e.value / e.error;
  }

  void
  check(const Result &r, const char *name)
  {
    // Size of the terms that must cancel: 2<tr D2> = <|dV|^2> per unit time.
    const double scale = r.jump_squared.value * r.collision_rate.value;
    std::cout << name << ": energy balance " << r.energy_balance.value << " +- "
              << r.energy_balance.error << " (z " << z_score(r.energy_balance)
              << ", terms ~ " << scale << "); jump variance balance "
              << r.jump_variance_balance.value << " +- "
              << r.jump_variance_balance.error << " (z "
              << z_score(r.jump_variance_balance) << "); rate balance "
              << r.collision_rate_balance.value << " +- "
              << r.collision_rate_balance.error << " (z "
              << z_score(r.collision_rate_balance) << "); T_tr " << r.T_tr.value
              << ", a2 " << r.a2.value << " +- " << r.a2.error << "; " << r.wall_seconds
              << " s\n";
    EXPECT_LT(std::abs(z_score(r.energy_balance)), 4.0);
    EXPECT_LT(std::abs(z_score(r.jump_variance_balance)), 4.0);
    EXPECT_LT(std::abs(z_score(r.collision_rate_balance)), 4.0);
    EXPECT_LT(r.energy_balance.error, 3e-3 * scale);
    EXPECT_LT(r.jump_variance_balance.error, 3e-3 * scale);
    EXPECT_EQ(r.bound_violations, 0u);
  }

  Settings
  settings(const std::uint64_t seed)
  {
    Settings s;
    s.n_walkers                    = 4000;
    s.seed                         = seed;
    s.n_threads                    = 2;
    s.burn_in_relaxation_times     = 20;
    s.measurement_relaxation_times = 300;
    s.progress                     = false;
    return s;
  }
} // namespace

TEST(MonteCarloEnergyBalance, LightIntruderWithBath)
{
  kernels::PhysicalParameters p;
  p.intruder_mass = 2.0;
  check(run_monte_carlo(p, true, true, settings(21)), "M = 2, bath");
}

TEST(MonteCarloEnergyBalance, EqualMassInelasticWithoutBath)
{
  kernels::PhysicalParameters p;
  p.intruder_mass = 1.0;
  p.restitution   = 0.5;
  check(run_monte_carlo(p, false, true, settings(22)), "M = 1, alpha = 0.5, no bath");
}

// The same identities for hard spheres, with the 3D jump moments
// (kernels::KramersMoyalCoefficients<3>) at the sampled velocities.
TEST(MonteCarloEnergyBalance, LightIntruderWithBath3D)
{
  kernels::PhysicalParameters p;
  p.dimension     = 3;
  p.intruder_mass = 2.0;
  check(run_monte_carlo(p, true, true, settings(23)), "d = 3, M = 2, bath");
}

TEST(MonteCarloEnergyBalance, EqualMassInelasticWithoutBath3D)
{
  kernels::PhysicalParameters p;
  p.dimension     = 3;
  p.intruder_mass = 1.0;
  p.restitution   = 0.5;
  check(run_monte_carlo(p, false, true, settings(24)),
        "d = 3, M = 1, alpha = 0.5, no bath");
}
