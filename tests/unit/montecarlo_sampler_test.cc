// The engine's collision sampler (CollisionSampler::try_collision, the very
// function the walkers call) against the exact jump moments of the kernels
// (kernels::KramersMoyalCoefficients<2>, themselves tested against quadrature): at a
// fixed intruder velocity V, candidates arrive at rate Lambda = 2 chi (B + E|w|),
// so over N candidates
//   r(V)  ~ Lambda * (accepted fraction),
//   D1(V) ~ Lambda * mean(1_acc dV),
//   2 D2(V) ~ Lambda * mean(1_acc dV dV^T),
// each within 4 standard errors (the per-candidate sample standard deviation
// times Lambda/sqrt(N)). Any bound B >= |V - u| must give the same answer, so every
// case is run with the tight bound and with a loose one. A sampler with a 1% wrong
// jump factor must fail the same comparison (the test can fail).
#include "monte_carlo/collision.h"

#include <kernels/gas.h>
#include <kernels/kramers_moyal.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  struct Comparison
  {
    double      worst_z = 0; ///< largest |estimate - kernel|/stderr over the 6 moments
    std::string report;
  };

  Comparison
  compare(const CollisionSampler                     &sampler,
          const kernels::KramersMoyalCoefficients<2> &km,
          const Vec2                                 &V,
          const double                                extra_bound,
          const long                                  n,
          const std::uint64_t                         seed)
  {
    const Vec2   c{{V[0] - sampler.u[0], V[1] - sampler.u[1]}};
    const double B      = std::hypot(c[0], c[1]) + extra_bound;
    const double lambda = sampler.candidate_rate(B);
    PhiloxStream rng(seed, 0);
    // Moments of X = 1_acc * (1, dVx, dVy, dVx^2, dVx dVy, dVy^2).
    double s[6] = {0, 0, 0, 0, 0, 0}, ss[6] = {0, 0, 0, 0, 0, 0};
    for (long i = 0; i < n; ++i)
    {
      Vec2 dV;
      if (!sampler.try_collision(c, B, rng, dV))
        continue;
      const double x[6] = {
          1.0, dV[0], dV[1], dV[0] * dV[0], dV[0] * dV[1], dV[1] * dV[1]};
      for (int j = 0; j < 6; ++j)
      {
        s[j] += x[j];
        ss[j] += x[j] * x[j];
      }
    }
    const kernels::JumpMoments<2> m        = km(V);
    const double                  exact[6] = {
                         m.rate, m.D1[0], m.D1[1], 2 * m.D2[0][0], 2 * m.D2[0][1], 2 * m.D2[1][1]};
    const char        *names[6] = {"r", "D1x", "D1y", "2D2xx", "2D2xy", "2D2yy"};
    Comparison         result;
    std::ostringstream out;
    out << "V = (" << V[0] << ", " << V[1] << "), B - |c| = " << extra_bound << ":";
    for (int j = 0; j < 6; ++j)
    {
      const double mean  = s[j] / n;
      const double var   = ss[j] / n - mean * mean;
      const double est   = lambda * mean;
      const double error = lambda * std::sqrt(var / n);
      // With B = |c| = 0 every candidate is accepted: the rate estimate is then
      // exactly Lambda = r(0), with zero variance.
      const double z = error > 0 ? (est - exact[j]) / error
                       : std::abs(est - exact[j]) <= 1e-12 * std::abs(exact[j])
                           ? 0.0
                           : INFINITY;
      result.worst_z = std::max(result.worst_z, std::abs(z));
      out << ' ' << names[j] << ' ' << est << " vs " << exact[j] << " (z " << z << ')';
    }
    result.report = out.str();
    return result;
  }
} // namespace

TEST(CollisionSampler, MatchesKramersMoyalCoefficients)
{
  const long n = 1500000;
  // Paper defaults (M = 100, k = 0.018) and a light intruder (M = m, alpha = 0.5,
  // k = 0.75) with a drifting gas.
  kernels::PhysicalParameters heavy;
  kernels::PhysicalParameters light;
  light.intruder_mass     = 1.0;
  light.restitution       = 0.5;
  light.gas_mean_velocity = {{0.4, -0.2}};
  std::uint64_t seed      = 1;
  double        worst     = 0;
  for (const auto &p : {heavy, light})
  {
    const auto                                 gas = kernels::gas_state(p);
    const CollisionSampler                     sampler(p, gas);
    const kernels::KramersMoyalCoefficients<2> km(p, gas);
    const double                               s = sampler.sigma;
    for (const Vec2 c : {Vec2{{0.0, 0.0}},
                         Vec2{{0.3 * s, 0.0}},
                         Vec2{{1.2 * s, -0.7 * s}},
                         Vec2{{-3.0 * s, 1.0 * s}}})
      for (const double extra : {0.0, 0.5 * s})
      {
        const Vec2 V{{c[0] + p.gas_mean_velocity[0], c[1] + p.gas_mean_velocity[1]}};
        const auto r = compare(sampler, km, V, extra, n, seed++);
        EXPECT_LT(r.worst_z, 4.0) << "M = " << p.intruder_mass << ": " << r.report;
        worst = std::max(worst, r.worst_z);
      }
  }
  std::cout << "worst |z| over the 96 moments: " << worst << "\n";
}

TEST(CollisionSampler, WrongJumpFactorIsDetected)
{
  // The same comparison with k off by 1% must fail: the test has the power to see
  // a wrong collision rule.
  kernels::PhysicalParameters p;
  p.intruder_mass                                = 1.0;
  const auto                                 gas = kernels::gas_state(p);
  CollisionSampler                           wrong(p, gas);
  const kernels::KramersMoyalCoefficients<2> km(p, gas);
  wrong.k *= 1.01;
  const auto r = compare(
      wrong, km, Vec2{{1.2 * wrong.sigma, -0.7 * wrong.sigma}}, 0.0, 1500000, 99);
  EXPECT_GT(r.worst_z, 6.0) << r.report;
  std::cout << "k off by 1%: worst |z| = " << r.worst_z << "\n";
}
