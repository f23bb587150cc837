// Kernel tests for the hard-sphere (d = 3) collision kernel W(V -> V + D) of a
// Gaussian gas, kernels/collision_kernel.h.
//
// The test of record: W is integrated as a black box (rate_density at Cartesian
// D) by an independent 3D quadrature in spherical jump coordinates about
// c_hat = (V - u)/|V - u| (W depends on D only through |D| and c.D_hat, so its
// peaks and the kink-free 1/q singularity line up with the coordinates), and
// its zeroth, first and half second moments must equal r, D1 and D2 of
// KramersMoyalCoefficients<3> (closed forms, themselves checked against a
// quadrature over the gas velocity in kernels_kramers_moyal_3d_test.cc) to
// 1e-11. The measure q^2 dq cancels the kernel's 1/q, so the integrand is
// smooth: Gauss-Legendre panels in q/(k sigma) and in x = cos(angle to c_hat),
// the trapezoidal rule in the azimuth. Then the exact facts of the master
// equation, pointwise (gain = loss for the equilibrium and the no-bath
// Maxwellians), W pointwise against the plane integral of the gas density its
// derivation rests on, the reach bound, the 1/q singularity and the symmetries.
#include "kernels/collision_kernel.h"
#include "kernels/gas.h"
#include "kernels/kramers_moyal.h"

#include <gsl/gsl_integration.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <vector>

using namespace granbath::kernels;

namespace
{
  using Vec3 = Vec<3>;
  using Mat3 = Mat<3>;

  PhysicalParameters
  parameters(const double M,
             const double alpha = 0.8,
             const Vec3  &u     = {{0.0, 0.0, 0.0}})
  {
    PhysicalParameters p;
    p.dimension         = 3;
    p.intruder_mass     = M;
    p.restitution       = alpha;
    p.gas_mean_velocity = u;
    return p;
  }

  double
  norm(const Vec3 &a)
  {
    return std::hypot(a[0], a[1], a[2]);
  }

  /// A generic unit direction (no component zero or equal to another).
  const Vec3 e_generic{{0.48, -0.6, 0.64}};

  /// Gauss-Legendre nodes and weights on [-1, 1] (GSL's tables).
  struct GaussLegendre
  {
    explicit GaussLegendre(const unsigned int n) : x(n), w(n)
    {
      gsl_integration_glfixed_table *t = gsl_integration_glfixed_table_alloc(n);
      for (unsigned int i = 0; i < n; ++i)
        gsl_integration_glfixed_point(-1.0, 1.0, i, &x[i], &w[i], t);
      gsl_integration_glfixed_table_free(t);
    }
    std::vector<double> x, w;
  };

  /// A product rule over jumps D = q (x axis + sqrt(1 - x^2)(cos f e1 + sin f e2)):
  /// q in [q_min, q_max] and x in [-1, 1] by Gauss-Legendre panels, the azimuth
  /// f by the trapezoidal rule. The weights carry d^3D = q^2 dq dx df.
  struct JumpRule
  {
    double       q_min = 0, q_max = 1;
    unsigned int n_q_panels = 1, n_x_panels = 2, n_phi = 8, n_gauss = 20;
  };

  template <class F>
  void
  integrate_jumps(const Vec3 &axis, const JumpRule &rule, const F &f)
  {
    const GaussLegendre gl(rule.n_gauss);
    // e1 across the axis (the axis is never along z here), e2 = axis x e1.
    const double l = std::hypot(axis[0], axis[1]);
    const Vec3   e1{{-axis[1] / l, axis[0] / l, 0.0}};
    const Vec3   e2{{axis[1] * e1[2] - axis[2] * e1[1],
                     axis[2] * e1[0] - axis[0] * e1[2],
                     axis[0] * e1[1] - axis[1] * e1[0]}};
    const double hq = (rule.q_max - rule.q_min) / rule.n_q_panels;
    const double hx = 2.0 / rule.n_x_panels;
    for (unsigned int pq = 0; pq < rule.n_q_panels; ++pq)
      for (unsigned int gq = 0; gq < rule.n_gauss; ++gq)
      {
        const double q  = rule.q_min + hq * (pq + 0.5 * (1 + gl.x[gq]));
        const double wq = 0.5 * hq * gl.w[gq] * q * q;
        for (unsigned int px = 0; px < rule.n_x_panels; ++px)
          for (unsigned int gx = 0; gx < rule.n_gauss; ++gx)
          {
            const double x  = -1.0 + hx * (px + 0.5 * (1 + gl.x[gx]));
            const double wx = 0.5 * hx * gl.w[gx];
            const double y  = std::sqrt(std::max(0.0, 1 - x * x));
            for (unsigned int t = 0; t < rule.n_phi; ++t)
            {
              // Offset so that no node sits on e1 or e2.
              const double phi = 2 * M_PI * (t + 0.37) / rule.n_phi;
              Vec3         D{};
              for (int i = 0; i < 3; ++i)
                D[i] = q * (x * axis[i] +
                            y * (std::cos(phi) * e1[i] + std::sin(phi) * e2[i]));
              f(D, wq * wx * 2 * M_PI / rule.n_phi);
            }
          }
      }
  }

  struct Moments
  {
    double rate = 0;
    Vec3   D1   = {};
    Mat3   D2   = {}; ///< half the second moment
  };

  /// The moments of W at V over jumps q/(k sigma) in [a_min, a_max]: panels of
  /// width k sigma in q (W is a Gaussian of that width along any ray), and in x
  /// panels of width 1/max(1, |c|/sigma) (at fixed q the exponent is a Gaussian
  /// of width sigma/|c| in x). k and sigma here are the spec's, not the kernel's.
  Moments
  quadrature_moments(const CollisionKernel<3> &W,
                     const PhysicalParameters &p,
                     const Vec3               &V,
                     const double              a_min,
                     const double              a_max,
                     const double              refine = 1.0)
  {
    const auto   gas   = gas_state(p);
    const double sigma = std::sqrt(gas.T_g / p.gas_mass), l = jump_factor(p) * sigma;
    const Vec3   u = p.gas_mean<3>();
    const Vec3   c{{V[0] - u[0], V[1] - u[1], V[2] - u[2]}};
    const double x = norm(c) / sigma;
    const Vec3   axis =
        x > 0 ? Vec3{{c[0] / norm(c), c[1] / norm(c), c[2] / norm(c)}} : e_generic;
    JumpRule rule;
    rule.q_min      = l * a_min;
    rule.q_max      = l * a_max;
    rule.n_q_panels = static_cast<unsigned int>(std::ceil(refine * (a_max - a_min)));
    rule.n_x_panels =
        static_cast<unsigned int>(std::ceil(refine * 2 * std::max(1.0, x)));
    rule.n_phi = static_cast<unsigned int>(std::ceil(refine * 8));
    Moments m;
    integrate_jumps(axis,
                    rule,
                    [&](const Vec3 &D, const double weight)
                    {
                      const double w = weight * W.rate_density(V, D);
                      m.rate += w;
                      for (int i = 0; i < 3; ++i)
                      {
                        m.D1[i] += w * D[i];
                        for (int j = 0; j < 3; ++j)
                          m.D2[i][j] += 0.5 * w * D[i] * D[j];
                      }
                    });
    return m;
  }

  /// The full moments: q/(k sigma) up to |c|/sigma + 12.
  Moments
  quadrature_moments(const CollisionKernel<3> &W,
                     const PhysicalParameters &p,
                     const Vec3               &V,
                     const double              refine = 1.0)
  {
    const Vec3 u = p.gas_mean<3>();
    const Vec3 c{{V[0] - u[0], V[1] - u[1], V[2] - u[2]}};
    return quadrature_moments(W, p, V, 0.0, norm(c) / W.sigma() + 12.0, refine);
  }

  struct Errors
  {
    double rate, D1, D2;
  };

  /// Relative errors: the rate's, D1's largest component over k (|c| + sigma) r
  /// (D1's own scale, nonzero at c = 0 where D1 is), D2's largest entry over its
  /// largest.
  Errors
  errors(const Moments &quad, const JumpMoments<3> &exact, const double scale_D1)
  {
    Errors e{std::abs(quad.rate / exact.rate - 1), 0, 0};
    double d2_max = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        d2_max = std::max(d2_max, std::abs(exact.D2[i][j]));
    for (int i = 0; i < 3; ++i)
    {
      e.D1 = std::max(e.D1, std::abs(quad.D1[i] - exact.D1[i]) / scale_D1);
      for (int j = 0; j < 3; ++j)
        e.D2 = std::max(e.D2, std::abs(quad.D2[i][j] - exact.D2[i][j]) / d2_max);
    }
    return e;
  }
} // namespace

TEST(CollisionKernel3D, MomentsAreTheKramersMoyalCoefficients)
{
  // M below the gas mass, M = 2 and near the Langevin limit; alpha in {0.8, 1};
  // |V - u|/sigma from 0 to 6 along a generic direction, u != 0. The rule is
  // checked against itself refined 1.5x in every direction at the widest case.
  double max_rate = 0, max_D1 = 0, max_D2 = 0;
  for (const double M : {0.3, 2.0, 1e3})
    for (const double alpha : {0.8, 1.0})
      for (const double x : {0.0, 0.3, 1.0, 2.5, 4.0, 6.0})
      {
        const auto                        p = parameters(M, alpha, {{0.2, -0.1, 0.3}});
        const auto                        gas = gas_state(p);
        const CollisionKernel<3>          W(p, gas);
        const KramersMoyalCoefficients<3> km(p, gas);
        const double                      sigma = W.sigma(), k = jump_factor(p);
        Vec3                              V{};
        for (int i = 0; i < 3; ++i)
          V[i] = p.gas_mean_velocity[i] + x * sigma * e_generic[i];
        const auto exact = km(V);
        const auto quad  = quadrature_moments(W, p, V);
        const auto e     = errors(quad, exact, k * (x + 1) * sigma * exact.rate);
        max_rate         = std::max(max_rate, e.rate);
        max_D1           = std::max(max_D1, e.D1);
        max_D2           = std::max(max_D2, e.D2);
        const auto where = "M=" + std::to_string(M) +
                           " alpha=" + std::to_string(alpha) +
                           " |c|/sigma=" + std::to_string(x);
        EXPECT_LT(e.rate, 1e-11) << where;
        EXPECT_LT(e.D1, 1e-11) << where;
        EXPECT_LT(e.D2, 1e-11) << where;
        if (M == 0.3 && alpha == 0.8 && x == 6.0)
        {
          const auto fine = quadrature_moments(W, p, V, 1.5);
          const auto ef   = errors(quad,
                                 {fine.rate, fine.D1, fine.D2, {}},
                                 k * (x + 1) * sigma * exact.rate);
          std::cout << "3D W moments, rule vs 1.5x refined: " << ef.rate << ", "
                    << ef.D1 << ", " << ef.D2 << "\n";
          EXPECT_LT(std::max({ef.rate, ef.D1, ef.D2}), 1e-12);
        }
      }
  std::cout
      << std::setprecision(3)
      << "3D moments of W vs KramersMoyalCoefficients<3>, max relative error: rate "
      << max_rate << ", D1 " << max_D1 << ", D2 " << max_D2 << "\n";
}

TEST(CollisionKernel3D, WrongJumpFactorIsDetected)
{
  // A kernel built with k 1% too large (through M, which enters nothing else)
  // must miss D1 by 1% and D2 by 2%, exactly the factors k'/k and (k'/k)^2. The
  // rate cannot see it: q^2 W = q (qW)_max(k) f(q/k), (qW)_max ~ 1/k^2, so
  // int q^2 W dq does not depend on k.
  const auto                        p   = parameters(5.0, 0.8, {{0.2, -0.1, 0.3}});
  const auto                        gas = gas_state(p);
  const KramersMoyalCoefficients<3> km(p, gas);
  auto                              p_wrong = p;
  p_wrong.intruder_mass = (p.intruder_mass + p.gas_mass) / 1.01 - p.gas_mass;
  const CollisionKernel<3> W_wrong(p_wrong, gas);
  ASSERT_NEAR(W_wrong.jump_factor() / jump_factor(p), 1.01, 1e-14);
  const double sigma = W_wrong.sigma(), k = jump_factor(p);
  Vec3         V{};
  for (int i = 0; i < 3; ++i)
    V[i] = p.gas_mean_velocity[i] + 1.5 * sigma * e_generic[i];
  auto exact = km(V);
  // The rule's panels follow the wrong kernel's width k' sigma.
  const auto quad = quadrature_moments(W_wrong, p_wrong, V);
  const auto e    = errors(quad, exact, k * 2.5 * sigma * exact.rate);
  EXPECT_LT(e.rate, 1e-11);
  EXPECT_GT(e.D1, 1e-3);
  EXPECT_GT(e.D2, 1e-3);
  for (int i = 0; i < 3; ++i)
  {
    exact.D1[i] *= 1.01;
    for (int j = 0; j < 3; ++j)
      exact.D2[i][j] *= 1.01 * 1.01;
  }
  const auto scaled = errors(quad, exact, k * 2.5 * sigma * exact.rate);
  EXPECT_LT(scaled.D1, 1e-11);
  EXPECT_LT(scaled.D2, 1e-11);
}

namespace
{
  /// The gain integral int W(V - D -> V) P(V - D) d^3D of the Maxwellian P of
  /// mass M at temperature T centred on u, by the jump rule about c_hat (the
  /// integrand depends on D only through |D| and c.D_hat). In q the integrand
  /// is a Gaussian of width s = sqrt(T/M) (P) times one of width
  /// sigma/|1/k - 1| (W at V - D: its exponent is (c.D_hat + (1/k - 1) q)^2);
  /// in x, P contributes exp(|c| q x/s^2).
  double
  gain_of_maxwellian(const CollisionKernel<3> &W,
                     const PhysicalParameters &p,
                     const Vec3               &V,
                     const double              T,
                     const double              refine = 1.0)
  {
    const double M = p.intruder_mass, s = std::sqrt(T / M), sigma = W.sigma();
    const double k    = W.jump_factor();
    const Vec3   u    = p.gas_mean<3>();
    const Vec3   c    = {{V[0] - u[0], V[1] - u[1], V[2] - u[2]}};
    const double cn   = norm(c);
    const Vec3   axis = cn > 0 ? Vec3{{c[0] / cn, c[1] / cn, c[2] / cn}} : e_generic;
    const double width =
        0.5 * std::min(s, sigma / std::max(1e-300, std::abs(1 / k - 1)));
    JumpRule rule;
    rule.q_max      = cn + 14 * s;
    rule.n_q_panels = static_cast<unsigned int>(std::ceil(refine * rule.q_max / width));
    const double lambda = cn * rule.q_max / (s * s);
    rule.n_x_panels     = static_cast<unsigned int>(
        std::ceil(refine * 2 * std::max({1.0, cn / sigma, lambda / 8})));
    rule.n_phi          = 4;
    const double norm_P = std::pow(2 * M_PI * s * s, -1.5);
    double       gain   = 0;
    integrate_jumps(axis,
                    rule,
                    [&](const Vec3 &D, const double weight)
                    {
                      const Vec3   from{{V[0] - D[0], V[1] - D[1], V[2] - D[2]}};
                      const Vec3   w{{from[0] - u[0], from[1] - u[1], from[2] - u[2]}};
                      const double P =
                          norm_P * std::exp(-(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) /
                                            (2 * s * s));
                      gain += weight * W.rate_density(from, D) * P;
                    });
    return gain;
  }

  /// r(V) P(V) for the same Maxwellian.
  double
  loss_of_maxwellian(const PhysicalParameters &p, const Vec3 &V, const double T)
  {
    const auto   gas = gas_state(p);
    const double M = p.intruder_mass, s2 = T / M;
    const Vec3   u  = p.gas_mean<3>();
    double       c2 = 0;
    for (int i = 0; i < 3; ++i)
      c2 += (V[i] - u[i]) * (V[i] - u[i]);
    return KramersMoyalCoefficients<3>(p, gas).collision_rate(V) *
           std::pow(2 * M_PI * s2, -1.5) * std::exp(-c2 / (2 * s2));
  }
} // namespace

TEST(CollisionKernel3D, ElasticGasKeepsTheMaxwellianAtTheBathTemperature)
{
  // alpha = 1: the gas is at T_b and the elastic kernel is in detailed balance
  // with the Maxwellian at T_b (centred on the gas mean), so its gain integral
  // equals its loss r(V) P(V) at every V (docs/physics.md, "Exact facts").
  double worst = 0;
  for (const double M : {0.5, 2.0, 25.0})
  {
    const auto p   = parameters(M, 1.0, {{0.2, -0.1, 0.3}});
    const auto gas = gas_state(p);
    ASSERT_NEAR(gas.T_g / p.bath_temperature, 1.0, 1e-14);
    const CollisionKernel<3> W(p, gas);
    const double             s = std::sqrt(gas.T_g / M);
    for (const double x : {0.0, 0.7, 2.0, 3.5})
    {
      Vec3 V{};
      for (int i = 0; i < 3; ++i)
        V[i] = p.gas_mean_velocity[i] + x * s * e_generic[i];
      const double gain = gain_of_maxwellian(W, p, V, gas.T_g);
      const double loss = loss_of_maxwellian(p, V, gas.T_g);
      worst             = std::max(worst, std::abs(gain / loss - 1));
      EXPECT_NEAR(gain / loss, 1.0, 1e-10) << "M=" << M << " |V-u|/s=" << x;
    }
  }
  std::cout << "elastic, Maxwellian at T_b: max |gain/loss - 1| = " << worst << "\n";
}

TEST(CollisionKernel3D, NoBathMaxwellianIsStationaryUnderTheGas)
{
  // Without the bath the gas alone drives the intruder to the Maxwellian at
  // T* = (1+alpha) M T_g/(2M + (1-alpha) m) centred on u: gain = loss at every
  // V (docs/physics.md, "Exact facts"). A wrong temperature must fail it.
  double worst = 0;
  for (const double M : {0.5, 2.0, 25.0})
    for (const double alpha : {0.0, 0.8})
    {
      const auto               p   = parameters(M, alpha, {{0.2, -0.1, 0.3}});
      const auto               gas = gas_state(p);
      const CollisionKernel<3> W(p, gas);
      const double T = (1 + alpha) * M * gas.T_g / (2 * M + (1 - alpha) * p.gas_mass);
      const double s = std::sqrt(T / M);
      for (const double x : {0.0, 0.7, 2.0, 3.5})
      {
        Vec3 V{};
        for (int i = 0; i < 3; ++i)
          V[i] = p.gas_mean_velocity[i] + x * s * e_generic[i];
        const double ratio =
            gain_of_maxwellian(W, p, V, T) / loss_of_maxwellian(p, V, T);
        worst = std::max(worst, std::abs(ratio - 1));
        EXPECT_NEAR(ratio, 1.0, 1e-10) << "M=" << M << " alpha=" << alpha << " x=" << x;
        if (x == 2.0)
        {
          const double off = gain_of_maxwellian(W, p, V, 1.01 * T) /
                             loss_of_maxwellian(p, V, 1.01 * T);
          EXPECT_GT(std::abs(off - 1), 1e-4);
        }
      }
    }
  std::cout << "no bath, Maxwellian at T*: max |gain/loss - 1| = " << worst << "\n";
}

TEST(CollisionKernel3D, GainQuadratureIsConverged)
{
  // The gain rule against itself refined 1.5x, at the narrowest W (M = 25).
  // Its change, 3e-13, is the size of the gain/loss misfit of the tests above:
  // the round-off of a sum of 2e6 positive terms, not truncation.
  const auto               p   = parameters(25.0, 0.8, {{0.2, -0.1, 0.3}});
  const auto               gas = gas_state(p);
  const CollisionKernel<3> W(p, gas);
  const double             T = 1.8 * 25.0 * gas.T_g / (50.0 + 0.2);
  const double             s = std::sqrt(T / 25.0);
  Vec3                     V{};
  for (int i = 0; i < 3; ++i)
    V[i] = p.gas_mean_velocity[i] + 3.5 * s * e_generic[i];
  EXPECT_NEAR(
      gain_of_maxwellian(W, p, V, T, 1.5) / gain_of_maxwellian(W, p, V, T), 1.0, 1e-12);
}

TEST(CollisionKernel3D, ReachBoundsTheTail)
{
  // The fraction of r(V) beyond reach(V, n) = k(|c| + n sigma), by the jump rule
  // over q/(k sigma) in [|c|/sigma + n, |c|/sigma + n + 14], must stay below
  // reach_tail_bound(n) = e^{-n^2/2} + 4 Q(n); at c = 0 it is e^{-n^2/2}
  // exactly. n = 8 leaves < 1.6e-14 of r. In units of k sigma the rule and the
  // fraction depend on M only through the values of k: two masses suffice.
  double worst_ratio = 0;
  for (const double M : {0.5, 1e4})
  {
    const auto                        p   = parameters(M, 0.8, {{0.2, -0.1, 0.3}});
    const auto                        gas = gas_state(p);
    const CollisionKernel<3>          W(p, gas);
    const KramersMoyalCoefficients<3> km(p, gas);
    const double                      sigma = W.sigma(), k = jump_factor(p);
    for (const double x : {0.0, 0.5, 2.0, 8.0, 20.0})
    {
      Vec3 V{};
      for (int i = 0; i < 3; ++i)
        V[i] = p.gas_mean_velocity[i] + x * sigma * e_generic[i];
      EXPECT_NEAR(W.reach(V, 8.0) / (k * (x + 8.0) * sigma), 1.0, 1e-14);
      for (const double n : {3.0, 5.0, 8.0})
      {
        const double a0       = W.reach(V, n) / (k * sigma);
        const auto   tail     = quadrature_moments(W, p, V, a0, a0 + 14.0);
        const double fraction = tail.rate / km.collision_rate(V);
        const double bound    = CollisionKernel<3>::reach_tail_bound(n);
        worst_ratio           = std::max(worst_ratio, fraction / bound);
        EXPECT_LT(fraction, bound) << "M=" << M << " x=" << x << " n=" << n;
        if (x == 0.0)
        {
          EXPECT_NEAR(fraction / std::exp(-0.5 * n * n), 1.0, 1e-10);
        }
        if (n == 8.0)
        {
          EXPECT_LT(fraction, 1.6e-14);
        }
      }
    }
  }
  EXPECT_LT(CollisionKernel<3>::reach_tail_bound(8.0), 1.6e-14);
  std::cout << "3D tail beyond reach: worst fraction/bound " << worst_ratio << "\n";
}

TEST(CollisionKernel3D, IsThePlaneIntegralOfTheGasDensity)
{
  // The derivation's step, pointwise: for D = -k a s (s = -D/q, a = q/k),
  //   W = chi/(k^3 a) int d^3v p(v) delta(v.s - (V.s - a)),
  // the 3D Gaussian integrated over the plane v.s = V.s - a (here by
  // Gauss-Legendre panels over +-9 sigma about the foot of u on the plane), so
  // it checks the prefactor and the 1/q at once, independently of the moments.
  const GaussLegendre gl(16);
  double              worst = 0;
  for (const double M : {0.5, 5.0, 1e4})
  {
    const auto               p   = parameters(M, 0.8, {{0.2, -0.1, 0.3}});
    const auto               gas = gas_state(p);
    const CollisionKernel<3> W(p, gas);
    const double k = jump_factor(p), sigma = std::sqrt(gas.T_g / p.gas_mass);
    const Vec3   u = p.gas_mean<3>();
    for (const Vec3 c :
         {Vec3{{0.0, 0.0, 0.0}}, Vec3{{0.4, 0.9, -0.3}}, Vec3{{-3.0, 2.5, 1.0}}})
      for (const double a_over_sigma : {1e-9, 0.3, 1.0, 2.5, 5.0})
        for (const Vec3 n :
             {Vec3{{0.6, 0.0, 0.8}}, e_generic, Vec3{{-0.36, 0.48, -0.8}}})
        {
          Vec3 V{}, s{};
          for (int i = 0; i < 3; ++i)
          {
            V[i] = u[i] + c[i] * sigma;
            s[i] = -n[i];
          }
          const double q = k * a_over_sigma * sigma;
          const Vec3   D{{q * n[0], q * n[1], q * n[2]}};
          // An orthonormal pair across s.
          const double l = std::hypot(s[0], s[1]);
          const Vec3   t1 =
              l > 0 ? Vec3{{-s[1] / l, s[0] / l, 0.0}} : Vec3{{1.0, 0.0, 0.0}};
          const Vec3 t2{{s[1] * t1[2] - s[2] * t1[1],
                         s[2] * t1[0] - s[0] * t1[2],
                         s[0] * t1[1] - s[1] * t1[0]}};
          // Points on the plane: v = u + w_s s + x t1 + y t2, with the gas
          // velocity about u across s integrated over x, y.
          double v_s = -a_over_sigma * sigma;
          for (int i = 0; i < 3; ++i)
            v_s += (V[i] - u[i]) * s[i];
          double       plane = 0;
          const double h     = sigma;
          for (int px = -9; px < 9; ++px)
            for (unsigned int gx = 0; gx < gl.x.size(); ++gx)
              for (int py = -9; py < 9; ++py)
                for (unsigned int gy = 0; gy < gl.x.size(); ++gy)
                {
                  const double x  = h * (px + 0.5 * (1 + gl.x[gx]));
                  const double y  = h * (py + 0.5 * (1 + gl.x[gy]));
                  double       w2 = 0;
                  for (int i = 0; i < 3; ++i)
                  {
                    const double w = v_s * s[i] + x * t1[i] + y * t2[i];
                    w2 += w * w;
                  }
                  plane += 0.25 * h * h * gl.w[gx] * gl.w[gy] *
                           std::exp(-w2 / (2 * sigma * sigma)) *
                           std::pow(2 * M_PI * sigma * sigma, -1.5);
                }
          const double expected = gas.chi / (k * k * k * a_over_sigma * sigma) * plane;
          const double value    = W.rate_density(V, D);
          if (expected > 1e-250 * W.max_q_rate_density() / q)
          {
            // Relative error of exp(-x) is ~ x ulp: allow for the exponent.
            const double x = -std::log(q * expected / W.max_q_rate_density());
            worst          = std::max(worst, std::abs(value / expected - 1) / (1 + x));
            EXPECT_NEAR(value / expected, 1.0, 1e-13 * (1 + x))
                << "M=" << M << " c=" << c[0] << "," << c[1] << "," << c[2]
                << " a=" << a_over_sigma;
          }
        }
  }
  std::cout << "3D W vs plane integral of the gas density: max relative error/(1 + "
               "exponent) "
            << worst << "\n";
}

TEST(CollisionKernel3D, SingularityAndForms)
{
  // W is +infinity at D = 0 and q W tends to (qW)_max e^{-(c.D_hat)^2/(2 sigma^2)}
  // along every ray, down to subnormal q; the Cartesian, spherical and q W
  // forms agree; q W never exceeds its maximum, which the head-on jump
  // D = -k c attains.
  const auto               p   = parameters(2.0, 0.8, {{0.2, -0.1, 0.3}});
  const auto               gas = gas_state(p);
  const CollisionKernel<3> W(p, gas);
  const double             sigma = W.sigma(), k = W.jump_factor();
  const Vec3               u = p.gas_mean<3>();
  for (const double x : {0.0, 0.4, 3.0})
  {
    Vec3 V{}, c{};
    for (int i = 0; i < 3; ++i)
    {
      c[i] = x * sigma * e_generic[i];
      V[i] = u[i] + c[i];
    }
    EXPECT_EQ(W.rate_density(V, {{0.0, 0.0, 0.0}}),
              std::numeric_limits<double>::infinity());
    EXPECT_EQ(W.rate_density_spherical(V, 0.0, e_generic),
              std::numeric_limits<double>::infinity());
    const Vec3   s{{0.6, 0.0, -0.8}};
    const double b = c[0] * s[0] + c[1] * s[1] + c[2] * s[2];
    const double limit =
        W.max_q_rate_density() * std::exp(-b * b / (2 * sigma * sigma));
    EXPECT_NEAR(W.q_rate_density(V, 0.0, s) / limit, 1.0, 1e-15);
    // 1e-300 is below 2^-900, where the kernel rescales D before normalising.
    for (const double q : {1e-3 * k * sigma, 1e-30, 1e-300})
    {
      const Vec3 D{{q * s[0], q * s[1], q * s[2]}};
      EXPECT_NEAR(q * W.rate_density(V, D) / W.q_rate_density(V, q, s),
                  1.0,
                  1e-15 + x * x * 2e-16)
          << "x=" << x << " q=" << q;
    }
    // Below (qW)_max/DBL_MAX W is not representable: +infinity, like D = 0.
    const double q_tiny =
        1e-3 * W.max_q_rate_density() / std::numeric_limits<double>::max();
    EXPECT_EQ(W.rate_density(V, {{q_tiny * s[0], q_tiny * s[1], q_tiny * s[2]}}),
              std::numeric_limits<double>::infinity());
    for (const double a : {0.1, 1.0, 4.0})
    {
      const double q = a * k * sigma;
      const Vec3   D{{q * e_generic[1], q * e_generic[2], q * e_generic[0]}};
      const Vec3   dir{{e_generic[1], e_generic[2], e_generic[0]}};
      EXPECT_NEAR(
          W.rate_density(V, D) / W.rate_density_spherical(V, q, dir), 1.0, 1e-14);
      EXPECT_NEAR(W.q_rate_density(V, q, dir) / (q * W.rate_density(V, D)), 1.0, 1e-14);
      EXPECT_LE(W.q_rate_density(V, q, dir), W.max_q_rate_density());
    }
    if (x > 0)
    {
      const Vec3 head_on{{-k * c[0], -k * c[1], -k * c[2]}};
      EXPECT_NEAR(norm(head_on) * W.rate_density(V, head_on) / W.max_q_rate_density(),
                  1.0,
                  1e-14);
    }
  }
  EXPECT_NEAR(W.max_q_rate_density() * k * k * std::sqrt(2 * M_PI) * sigma / gas.chi,
              1.0,
              1e-15);
}

TEST(CollisionKernel3D, Symmetries)
{
  // W depends on V only through c = V - u (to the bit), and for u = 0 it is
  // invariant under a rotation of V and D together.
  const Vec3 u{{0.2, -0.1, 0.3}};
  for (const double M : {0.5, 25.0})
  {
    const auto               p_u = parameters(M, 0.8, u);
    const auto               p_0 = parameters(M, 0.8);
    const auto               gas = gas_state(p_u);
    const CollisionKernel<3> W_u(p_u, gas), W_0(p_0, gas);
    const double             l = W_u.jump_factor() * W_u.sigma();
    // A rotation by 1.234 about the unit axis n (Rodrigues).
    const Vec3   n{{0.0, 0.6, 0.8}};
    const double ca = std::cos(1.234), sa = std::sin(1.234);
    const auto   rotate = [&](const Vec3 &v)
    {
      const double nv = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
      const Vec3   nxv{{n[1] * v[2] - n[2] * v[1],
                        n[2] * v[0] - n[0] * v[2],
                        n[0] * v[1] - n[1] * v[0]}};
      Vec3         r{};
      for (int i = 0; i < 3; ++i)
        r[i] = v[i] * ca + nxv[i] * sa + n[i] * nv * (1 - ca);
      return r;
    };
    for (const Vec3 V : {Vec3{{0.1, 0.4, -0.3}}, Vec3{{-2.0, 1.3, 0.7}}})
      for (const Vec3 D_over_l : {Vec3{{0.2, -0.1, 0.05}}, Vec3{{-1.5, 2.0, 0.4}}})
      {
        const Vec3 D{{D_over_l[0] * l, D_over_l[1] * l, D_over_l[2] * l}};
        const Vec3 c{{V[0] - u[0], V[1] - u[1], V[2] - u[2]}};
        EXPECT_EQ(W_u.rate_density(V, D), W_0.rate_density(c, D));
        const double value    = W_0.rate_density(c, D);
        const double exponent = -std::log(norm(D) * value / W_0.max_q_rate_density());
        EXPECT_NEAR(W_0.rate_density(rotate(c), rotate(D)) / value,
                    1.0,
                    2e-15 * (1 + exponent));
      }
  }
}

TEST(CollisionKernel3D, RejectsOtherDimensions)
{
  auto       p   = parameters(10.0);
  const auto gas = gas_state(p);
  p.dimension    = 2;
  EXPECT_THROW(CollisionKernel<3>(p, gas), std::invalid_argument);
  EXPECT_THROW(CollisionKernel<2>(parameters(10.0), gas), std::invalid_argument);
}
