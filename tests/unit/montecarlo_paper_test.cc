// The paper's setting (PhysicalParameters{}: M = 100, alpha = 0.8, phi = 0.00785,
// bath on): the exact master equation against the Langevin theory.
//
// How far from Langevin should the exact T_tr be? The large-mass expansion of the
// jump moments (docs/physics.md) adds relative O(eps^2) = 1% corrections to D1 and D2,
// but in the energy balance they nearly cancel: inserting them with a Gaussian
// P(V) gives Gamma dT = gamma_g eps^2 [T - T^2/(2T_g) + T_g'(3T/(2T_g) - 2)],
// i.e. dT = +5.5e-5 (1.2e-4 relative). The test computes the same shift without
// the expansion (the exact kernels averaged over a Gaussian of temperature T, and
// the energy balance solved for T by quadrature): the "Gaussian closure" T. Both
// references sit far inside the error bar we can afford (~1e-3 relative), so
// comparing to Langevin at 4 sigma is meaningful and the test says so in its
// output. Non-Gaussian corrections (a2) enter the balance at O(eps^2 a2), smaller
// still.
//
// The collision frequency omega = chi sqrt(2 pi) sqrt(T_g/m + T_tr/M) is <r(V)>
// over a Gaussian P(V); the exact <r> differs from it at O(eps^4 a2), far below
// the ~2e-4 relative precision of the measured rate. The measured rate must also
// equal <r(V)> sampled from the kernels (an identity of the master equation).
//
// The initial decay rate of C(t): -C'(0)/C(0) = gamma_b/M - <V.D1>/<|V|^2>, which
// for the expanded D1 is Gamma/M - gamma_g/M eps^2 (1 - T/(2T_g)) = Gamma/M (1 -
// 0.48%); the neglected terms are O(eps^4) ~ 1e-4 relative, we allow 1e-3.
#include "monte_carlo/monte_carlo.h"

#include <kernels/gas.h>
#include <kernels/kramers_moyal.h>
#include <kernels/langevin.h>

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

  /// <f(|V|)> over an isotropic 2D Gaussian of temperature T (Simpson's rule on
  /// x = |V| sqrt(M/T) in [0, 14]; the integrand x e^{-x^2/2} f is smooth).
  template <class F>
  double
  gaussian_average(const F &f, const double T, const double M)
  {
    const int    n = 4000;
    const double h = 14.0 / n, scale = std::sqrt(T / M);
    double       s = 0.0;
    for (int i = 0; i <= n; ++i)
    {
      const double x = i * h;
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      s += w * x * std::exp(-0.5 * x * x) * f(x * scale);
    }
    return s * h / 3.0;
  }

  /// T at which the exact energy balance holds for a Gaussian P(V) (u = 0).
  double
  gaussian_closure_temperature(const kernels::PhysicalParameters &p)
  {
    const auto                                 gas = kernels::gas_state(p);
    const kernels::KramersMoyalCoefficients<2> km(p, gas);
    const double                               M = p.intruder_mass, a = p.bath_drag / M;
    const auto                                 balance = [&](const double T)
    {
      const double vd1 =
          gaussian_average([&](double v) { return v * km.drift_radial(v); }, T, M);
      const double trd2 = gaussian_average(
          [&](double v)
          { return km.diffusion_parallel(v) + km.diffusion_perpendicular(v); },
          T,
          M);
      return 2 * vd1 + 2 * trd2 - 2 * a * (2 * T / M) + 4 * a * p.bath_temperature / M;
    };
    double lo = 0.3, hi = 0.7; // balance(lo) > 0 > balance(hi)
    for (int i = 0; i < 100; ++i)
    {
      const double mid             = 0.5 * (lo + hi);
      (balance(mid) > 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
} // namespace

TEST(MonteCarloPaper, HeavyIntruderAgainstLangevinTheory)
{
  const kernels::PhysicalParameters p; // the paper's defaults, M = 100
  const auto                        gas = kernels::gas_state(p);
  const auto theory                     = kernels::langevin_theory(p, gas, true, true);

  Settings s;
  s.n_walkers                    = 4000;
  s.seed                         = 100;
  s.n_threads                    = 2;
  s.burn_in_relaxation_times     = 10;
  s.measurement_relaxation_times = 250;
  s.progress                     = false;
  const Result r                 = run_monte_carlo(p, true, true, s);

  const double T_closure = gaussian_closure_temperature(p);
  const double omega     = gas.chi * std::sqrt(2 * M_PI) *
                       std::sqrt(gas.T_g / p.gas_mass + theory.T_tr / p.intruder_mass);
  const double eps2 = p.gas_mass / p.intruder_mass;
  const double decay_expected =
      theory.Gamma / p.intruder_mass -
      theory.gamma_g / p.intruder_mass * eps2 * (1 - theory.T_tr / (2 * gas.T_g));

  std::cout << "T_tr = " << r.T_tr.value << " +- " << r.T_tr.error << "; Langevin "
            << theory.T_tr << " (z " << z_score(r.T_tr, theory.T_tr)
            << "), Gaussian closure " << T_closure << " (z "
            << z_score(r.T_tr, T_closure) << "), expected shift "
            << T_closure - theory.T_tr << " = "
            << (T_closure - theory.T_tr) / r.T_tr.error << " error bars\n"
            << "a2 = " << r.a2.value << " +- " << r.a2.error << "\n"
            << "collision rate = " << r.collision_rate.value << " +- "
            << r.collision_rate.error << "; omega " << omega << " (z "
            << z_score(r.collision_rate, omega) << "); <r(V)> "
            << r.kernel_collision_rate.value << " +- " << r.kernel_collision_rate.error
            << "\n"
            << "initial decay rate = " << r.initial_decay_rate.value << " +- "
            << r.initial_decay_rate.error << "; Gamma/M "
            << theory.Gamma / p.intruder_mass << ", with the O(eps^2) shift "
            << decay_expected << "\n"
            << "D_tr = " << r.D_tr.value << " +- " << r.D_tr.error << " (Langevin "
            << theory.D_tr << ")\n"
            << "energy balance = " << r.energy_balance.value << " +- "
            << r.energy_balance.error << "\n"
            << r.collisions << " collisions, " << r.candidates << " candidates, "
            << r.cap_events << " expired horizons, " << r.bound_violations
            << " bound violations, " << r.wall_seconds << " s\n";

  // The finite-mass shift is far below the error bar: the Langevin comparison is
  // meaningful (and the exact-coefficient reference agrees as well).
  EXPECT_LT(std::abs(T_closure - theory.T_tr), 0.25 * r.T_tr.error);
  EXPECT_LT(std::abs(z_score(r.T_tr, theory.T_tr)), 4.0);
  EXPECT_LT(std::abs(z_score(r.T_tr, T_closure)), 4.0);
  EXPECT_LT(r.T_tr.error / r.T_tr.value, 1.5e-3);

  EXPECT_LT(std::abs(z_score(r.collision_rate, omega)), 4.0);
  EXPECT_LT(r.collision_rate.error / r.collision_rate.value, 5e-4);
  EXPECT_LT(std::abs(z_score(r.collision_rate_balance, 0.0)), 4.0);

  EXPECT_LT(std::abs(r.initial_decay_rate.value / decay_expected - 1.0), 1e-3);
  EXPECT_LT(std::abs(z_score(r.energy_balance, 0.0)), 4.0);
  EXPECT_EQ(r.bound_violations, 0u);
  EXPECT_GT(r.candidates, 10'000'000u);
}

// Hard spheres (d = 3) at a large mass, M = 1000 (eps^2 = m/M = 1e-3), with the
// bath: the master equation tends to the Langevin limit as M grows, with
// relative corrections O(eps^2) in D1 and D2 (2D at M = 100: +1.2e-4 in T_tr,
// +0.3% in D_tr; at M = 1000 ten times smaller), far below this test's error
// bars (~2e-3 relative for T_tr, ~1% for D_tr). So T_tr and D_tr must match the
// 3D kernels::langevin_theory (T_tr = (gamma_b T_b + gamma_g T_g')/Gamma with the
// 3D gamma_g = (2/3) omega0 (1+alpha) m, D_tr = T_tr/Gamma) within 4 standard
// errors, and the mean velocity vanish.
TEST(MonteCarloPaper, SpheresHeavyIntruderAgainstLangevinTheory)
{
  kernels::PhysicalParameters p;
  p.dimension     = 3;
  p.intruder_mass = 1000.0;
  Settings s;
  s.n_walkers                          = 1000;
  s.seed                               = 3;
  s.n_threads                          = 2;
  s.burn_in_relaxation_times           = 10;
  s.measurement_relaxation_times       = 200;
  s.evaluate_jump_moments              = false; // 2D only
  s.progress                           = false;
  const Result                  r      = run_monte_carlo(p, true, true, s);
  const kernels::GasState       gas    = kernels::gas_state(p);
  const kernels::LangevinTheory theory = kernels::langevin_theory(p, gas, true, true);
  std::cout << "d = 3, M = 1000: T_tr = " << r.T_tr.value << " +- " << r.T_tr.error
            << " vs Langevin " << theory.T_tr << " (z " << z_score(r.T_tr, theory.T_tr)
            << "); D_tr = " << r.D_tr.value << " +- " << r.D_tr.error << " vs "
            << theory.D_tr << " (z " << z_score(r.D_tr, theory.D_tr)
            << "); a2 = " << r.a2.value << " +- " << r.a2.error << "; " << r.collisions
            << " collisions, " << r.wall_seconds << " s\n";
  EXPECT_EQ(r.dimension, 3u);
  EXPECT_LT(std::abs(z_score(r.T_tr, theory.T_tr)), 4.0);
  EXPECT_LT(std::abs(z_score(r.D_tr, theory.D_tr)), 4.0);
  EXPECT_LT(std::abs(z_score(r.a2, 0.0)), 4.0);
  // Error bars small enough to mean something.
  EXPECT_LT(r.T_tr.error, 5e-3 * theory.T_tr);
  EXPECT_LT(r.D_tr.error, 2e-2 * theory.D_tr);
  for (unsigned int d = 0; d < 3; ++d)
    EXPECT_LT(std::abs(r.mean_velocity[d].value) / r.mean_velocity[d].error, 4.0);
  EXPECT_EQ(r.bound_violations, 0u);
}
