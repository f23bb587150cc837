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

#include <boost/math/quadrature/gauss_kronrod.hpp>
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
  compare(const CollisionSampler<2>                  &sampler,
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

TEST(CollisionSampler2D, MatchesKramersMoyalCoefficients)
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
    const CollisionSampler<2>                  sampler(p, gas);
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

TEST(CollisionSampler2D, WrongJumpFactorIsDetected)
{
  // The same comparison with k off by 1% must fail: the test has the power to see
  // a wrong collision rule.
  kernels::PhysicalParameters p;
  p.intruder_mass                                = 1.0;
  const auto                                 gas = kernels::gas_state(p);
  CollisionSampler<2>                        wrong(p, gas);
  const kernels::KramersMoyalCoefficients<2> km(p, gas);
  wrong.k *= 1.01;
  const auto r = compare(
      wrong, km, Vec2{{1.2 * wrong.sigma, -0.7 * wrong.sigma}}, 0.0, 1500000, 99);
  EXPECT_GT(r.worst_z, 6.0) << r.report;
  std::cout << "k off by 1%: worst |z| = " << r.worst_z << "\n";
}

// Hard spheres (d = 3). No 3D Kramers-Moyal coefficients exist here, so the
// references are computed by quadrature over the Gaussian partner
// w = v - u ~ N(0, sigma^2 I_3), with g = c - w:
//   r(V)     = chi E int ds (g.s)_+           = pi chi E|g|,
//   D1(V)    = -k chi E int ds (g.s)_+^2 s    = -k chi (pi/2) E[|g| g],
//   tr 2D2   = k^2 chi E int ds (g.s)_+^3     = k^2 chi (pi/2) E|g|^3
// (the sphere integrals by mu = cos(s, g): 2 pi int_0^1 mu^n dmu). The
// expectations are taken with c along the polar axis: g.c-hat = |c| - rho cos t,
// |g|^2 = |c|^2 + rho^2 - 2 |c| rho cos t, the radius rho of w against its
// density and t uniform in cos t, both by adaptive Gauss-Kronrod; D1 is along c.
// The sampler is held at fixed V and its accepted candidates counted: Lambda
// times the accepted fraction is the collision rate per unit time.
namespace
{
  struct Quadrature3D
  {
    double rate, D1_along_c, trace_2D2;
  };

  Quadrature3D
  quadrature(const CollisionSampler<3> &s, const double c_norm)
  {
    using boost::math::quadrature::gauss_kronrod;
    const double sigma = s.sigma;
    // E f = int_0^inf drho p(rho) (1/2) int_0^pi dt sin t f(rho, t),
    // p(rho) = sqrt(2/pi) rho^2 / sigma^3 exp(-rho^2/(2 sigma^2)).
    const auto expectation = [&](const auto &f)
    {
      const auto radial = [&](const double rho)
      {
        const auto angular = [&](const double t)
        { return 0.5 * std::sin(t) * f(rho, std::cos(t)); };
        const double inner =
            gauss_kronrod<double, 31>::integrate(angular, 0.0, M_PI, 15, 1e-13);
        return std::sqrt(2.0 / M_PI) * rho * rho / (sigma * sigma * sigma) *
               std::exp(-0.5 * rho * rho / (sigma * sigma)) * inner;
      };
      return gauss_kronrod<double, 31>::integrate(radial, 0.0, 14.0 * sigma, 15, 1e-12);
    };
    const auto g_norm = [&](const double rho, const double ct)
    {
      return std::sqrt(
          std::max(0.0, c_norm * c_norm + rho * rho - 2.0 * c_norm * rho * ct));
    };
    Quadrature3D q;
    q.rate = M_PI * s.chi *
             expectation([&](double rho, double ct) { return g_norm(rho, ct); });
    q.D1_along_c = -s.k * s.chi * (M_PI / 2.0) *
                   expectation([&](double rho, double ct)
                               { return g_norm(rho, ct) * (c_norm - rho * ct); });
    q.trace_2D2 = s.k * s.k * s.chi * (M_PI / 2.0) *
                  expectation([&](double rho, double ct)
                              { return std::pow(g_norm(rho, ct), 3); });
    return q;
  }

  /// Largest |z| of the sampler's r, D1 (3 components) and tr 2 D2 at c = V - u
  /// against quadrature for \p exact's physics, over \p n candidates with bound
  /// |c| + extra.
  Comparison
  compare_3d(const CollisionSampler<3> &sampler,
             const CollisionSampler<3> &reference,
             const Vec<3>              &c,
             const double               extra_bound,
             const long                 n,
             const std::uint64_t        seed)
  {
    const double c_norm = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    const double B      = c_norm + extra_bound;
    const double lambda = sampler.candidate_rate(B);
    PhiloxStream rng(seed, 0);
    // Moments of X = 1_acc * (1, dVx, dVy, dVz, |dV|^2).
    double s[5] = {0, 0, 0, 0, 0}, ss[5] = {0, 0, 0, 0, 0};
    for (long i = 0; i < n; ++i)
    {
      Vec<3> dV;
      if (!sampler.try_collision(c, B, rng, dV))
        continue;
      const double x[5] = {
          1.0, dV[0], dV[1], dV[2], dV[0] * dV[0] + dV[1] * dV[1] + dV[2] * dV[2]};
      for (int j = 0; j < 5; ++j)
      {
        s[j] += x[j];
        ss[j] += x[j] * x[j];
      }
    }
    const Quadrature3D q        = quadrature(reference, c_norm);
    const double       exact[5] = {q.rate,
                                   q.D1_along_c * c[0] / c_norm,
                                   q.D1_along_c * c[1] / c_norm,
                                   q.D1_along_c * c[2] / c_norm,
                                   q.trace_2D2};
    const char        *names[5] = {"r", "D1x", "D1y", "D1z", "tr2D2"};
    Comparison         result;
    std::ostringstream out;
    out << "c = (" << c[0] << ", " << c[1] << ", " << c[2]
        << "), B - |c| = " << extra_bound << ":";
    for (int j = 0; j < 5; ++j)
    {
      const double mean  = s[j] / n;
      const double var   = ss[j] / n - mean * mean;
      const double est   = lambda * mean;
      const double error = lambda * std::sqrt(var / n);
      const double z     = (est - exact[j]) / error;
      result.worst_z     = std::max(result.worst_z, std::abs(z));
      out << ' ' << names[j] << ' ' << est << " vs " << exact[j] << " (z " << z << ')';
    }
    result.report = out.str();
    return result;
  }
} // namespace

TEST(CollisionSampler3D, MatchesQuadratureOfTheMasterEquation)
{
  const long n = 1500000;
  // Spheres at the paper's M = 100 (k = 0.018) and a light intruder (M = m,
  // alpha = 0.5, k = 0.75).
  kernels::PhysicalParameters heavy;
  heavy.dimension                   = 3;
  kernels::PhysicalParameters light = heavy;
  light.intruder_mass               = 1.0;
  light.restitution                 = 0.5;
  std::uint64_t seed                = 1;
  double        worst               = 0;
  for (const auto &p : {heavy, light})
  {
    const CollisionSampler<3> sampler(p, kernels::gas_state(p));
    const double              s = sampler.sigma;
    for (const Vec<3> c : {Vec<3>{{0.3 * s, 0.0, 0.0}},
                           Vec<3>{{1.2 * s, -0.7 * s, 0.4 * s}},
                           Vec<3>{{-0.5 * s, 1.0 * s, -2.5 * s}}})
      for (const double extra : {0.0, 0.5 * s})
      {
        const auto r = compare_3d(sampler, sampler, c, extra, n, seed++);
        EXPECT_LT(r.worst_z, 4.0) << "M = " << p.intruder_mass << ": " << r.report;
        std::cout << "M = " << p.intruder_mass << ": " << r.report << "\n";
        worst = std::max(worst, r.worst_z);
      }
  }
  std::cout << "worst |z| over the 60 moments: " << worst << "\n";
}

TEST(CollisionSampler3D, WrongJumpFactorIsDetected)
{
  // k off by 1% must fail the comparison.
  kernels::PhysicalParameters p;
  p.dimension     = 3;
  p.intruder_mass = 1.0;
  const CollisionSampler<3> right(p, kernels::gas_state(p));
  CollisionSampler<3>       wrong = right;
  wrong.k *= 1.01;
  const double s = wrong.sigma;
  const auto   r =
      compare_3d(wrong, right, Vec<3>{{1.2 * s, -0.7 * s, 0.4 * s}}, 0.0, 1500000, 99);
  EXPECT_GT(r.worst_z, 6.0) << r.report;
  std::cout << "k off by 1%: worst |z| = " << r.worst_z << "\n";
}
