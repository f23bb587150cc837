// Kernel tests for the linear-Boltzmann collision kernel W(V -> V + D) of a
// Gaussian gas (d = 2), kernels/collision_kernel.h.
//
// The test of record: W is integrated as a black box (rate_density at Cartesian
// D) by an independent 2D quadrature in polar jump coordinates, and its zeroth
// moment, first moment and half second moment must equal r, D1 and D2 of
// KramersMoyalCoefficients<2> (closed forms, themselves tested against a quadrature
// over the gas velocity in kernels_kramers_moyal_test.cc) to 1e-10. The jump
// length is integrated in units of k sigma (the kernel's width: at M = 1e4 it is
// 2e-4 sigma), with Gauss-Legendre panels in q/(k sigma) and the periodic
// trapezoidal rule in the angle (W is analytic and periodic in the angle at
// fixed q > 0, so the rule converges exponentially). Beside it: W pointwise
// against the line integral of the gas density its derivation rests on, the
// D = 0 convention, the gas-frame shift and rotation symmetries, and the reach.
#include "kernels/collision_kernel.h"
#include "kernels/gas.h"
#include "kernels/kramers_moyal.h"

#include <gsl/gsl_integration.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <vector>

using namespace granbath::kernels;

namespace
{
  PhysicalParameters
  parameters(const double M, const double alpha = 0.8, const Vec2 &u = {{0.0, 0.0}})
  {
    PhysicalParameters p; // the paper's Fig. 1 setting otherwise
    p.intruder_mass     = M;
    p.restitution       = alpha;
    p.gas_mean_velocity = {{u[0], u[1], 0.0}};
    return p;
  }

  double
  norm(const Vec2 &a)
  {
    return std::hypot(a[0], a[1]);
  }

  double
  frobenius(const Mat2 &a)
  {
    return std::sqrt(a[0][0] * a[0][0] + a[0][1] * a[0][1] + a[1][0] * a[1][0] +
                     a[1][1] * a[1][1]);
  }

  /// Largest component difference relative to the norm of the reference.
  double
  relative_error(const Vec2 &a, const Vec2 &ref)
  {
    return std::max(std::abs(a[0] - ref[0]), std::abs(a[1] - ref[1])) / norm(ref);
  }

  double
  relative_error(const Mat2 &a, const Mat2 &ref)
  {
    double e = 0;
    for (unsigned int i = 0; i < 2; ++i)
      for (unsigned int j = 0; j < 2; ++j)
        e = std::max(e, std::abs(a[i][j] - ref[i][j]));
    return e / frobenius(ref);
  }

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

  struct QuadratureControl
  {
    double       panel_width = 1.0;  ///< radial panel width in units of k sigma
    unsigned int n_gauss     = 20;   ///< Gauss-Legendre points per panel
    double       theta_scale = 1.0;  ///< multiplies the angular point count
    double       cutoff      = 12.0; ///< q/(k sigma) up to |c|/sigma + cutoff
  };

  struct Moments
  {
    double rate = 0;
    Vec2   D1   = {};
    Mat2   D2   = {}; ///< half the second moment
  };

  /// The moments of W over jumps with a = q/(k sigma) in [a_min, a_max].
  ///
  /// At fixed a = q/(k sigma), with x = |c|/sigma, the exponent is
  /// -(x cos(phi) + a)^2/2 = const - (x^2/4) cos(2 phi) - a x cos(phi) (phi the
  /// angle from c): the product of exp(z cos(n phi)) factors, whose Fourier
  /// coefficients fall like exp(-m^2/(2 z_eff)) with z_eff = x^2 + a x. The
  /// N-point trapezoidal rule is exact below mode N, so N = sqrt(80 z_eff) + 24
  /// reaches round-off (the +24 covers the moments' trigonometric factors).
  /// k and sigma here are the spec's (kernels::jump_factor and sqrt(T_g/m)), not
  /// read from the kernel: they only scale the variables.
  Moments
  quadrature_moments(const CollisionKernel<2> &W,
                     const Vec2               &V,
                     const Vec2               &u,
                     const double              k,
                     const double              sigma,
                     const double              a_min,
                     const double              a_max,
                     const QuadratureControl  &control = {})
  {
    const GaussLegendre gl(control.n_gauss);
    const double        x = std::hypot(V[0] - u[0], V[1] - u[1]) / sigma;
    const unsigned int  n_panels =
        static_cast<unsigned int>(std::ceil((a_max - a_min) / control.panel_width));
    const double h = (a_max - a_min) / n_panels;
    const double l = k * sigma; // jump length unit

    Moments m;
    for (unsigned int panel = 0; panel < n_panels; ++panel)
      for (unsigned int g = 0; g < control.n_gauss; ++g)
      {
        const double       a       = a_min + h * (panel + 0.5 * (1.0 + gl.x[g]));
        const double       q       = l * a;
        const double       w_q     = 0.5 * h * gl.w[g] * l * q; // d^2D = q dq dtheta
        const unsigned int n_theta = static_cast<unsigned int>(
            std::ceil(control.theta_scale * (std::sqrt(80.0 * (x * x + a * x)) + 24)));
        const double w_theta = 2.0 * M_PI / n_theta;
        for (unsigned int t = 0; t < n_theta; ++t)
        {
          // Offset so that no node sits on an axis or on c.
          const double theta = (t + 0.37) * w_theta;
          const Vec2   D{{q * std::cos(theta), q * std::sin(theta)}};
          const double w = w_q * w_theta * W.rate_density(V, D);
          m.rate += w;
          for (unsigned int i = 0; i < 2; ++i)
          {
            m.D1[i] += w * D[i];
            for (unsigned int j = 0; j < 2; ++j)
              m.D2[i][j] += 0.5 * w * D[i] * D[j];
          }
        }
      }
    return m;
  }

  /// The full moments: a in [0, |c|/sigma + cutoff].
  Moments
  quadrature_moments(const CollisionKernel<2> &W,
                     const PhysicalParameters &p,
                     const GasState           &gas,
                     const Vec2               &V,
                     const QuadratureControl  &control = {})
  {
    const double sigma = std::sqrt(gas.T_g / p.gas_mass);
    const double x =
        std::hypot(V[0] - p.gas_mean_velocity[0], V[1] - p.gas_mean_velocity[1]) /
        sigma;
    return quadrature_moments(
        W, V, p.gas_mean<2>(), jump_factor(p), sigma, 0.0, x + control.cutoff, control);
  }

  struct MaxError
  {
    double value = 0;
    void
    update(const double e)
    {
      value = std::max(value, e);
    }
  };

  /// Intruder velocities for mass M: V = u + v sqrt(T_b/M) (cos, sin)(angle),
  /// with v the speed in intruder thermal speeds (bath temperature T_b).
  std::vector<Vec2>
  velocities(const PhysicalParameters &p)
  {
    const double      v_th = std::sqrt(p.bath_temperature / p.intruder_mass);
    std::vector<Vec2> result;
    for (const double v : {0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 12.0})
      for (const double angle : {0.7, 2.3, -1.9})
      {
        if (v == 0.0 && angle != 0.7)
          continue;
        result.push_back({{p.gas_mean_velocity[0] + v * v_th * std::cos(angle),
                           p.gas_mean_velocity[1] + v * v_th * std::sin(angle)}});
      }
    return result;
  }
} // namespace

TEST(CollisionKernel, QuadratureIsConverged)
{
  // The reference quadrature against itself with half-width panels, more Gauss
  // points, 1.5x the angular points and a wider cutoff, at the widest kernels
  // (M = 0.5, alpha = 0: large k) and the largest |c|/sigma of the moment test.
  const auto               p   = parameters(0.5, 0.0, {{0.3, -0.2}});
  const auto               gas = gas_state(p);
  const CollisionKernel<2> W(p, gas);
  QuadratureControl        fine;
  fine.panel_width = 0.5;
  fine.n_gauss     = 24;
  fine.theta_scale = 1.5;
  fine.cutoff      = 16.0;
  MaxError err;
  for (const Vec2 &V : velocities(p))
  {
    const auto a = quadrature_moments(W, p, gas, V);
    const auto b = quadrature_moments(W, p, gas, V, fine);
    err.update(std::abs(a.rate / b.rate - 1));
    err.update(relative_error(a.D2, b.D2));
    if (norm(b.D1) > 1e-3 * W.jump_factor() * b.rate * W.sigma())
      err.update(relative_error(a.D1, b.D1));
  }
  std::cout << "quadrature self-convergence (max relative change): " << err.value
            << "\n";
  EXPECT_LT(err.value, 1e-13);
}

TEST(CollisionKernel, MomentsAreTheKramersMoyalCoefficients)
{
  // M from below the gas mass to the Langevin limit, alpha in {0, 0.8, 1},
  // |V - u| from 0 to 12 intruder thermal speeds sqrt(T_b/M) in three directions
  // (none along an axis), u = 0 and u != 0.
  const std::vector<double>  masses{0.5, 1.0, 2.0, 5.0, 25.0, 100.0, 1e4};
  std::map<double, MaxError> e_rate, e_d1, e_d2;
  unsigned int               n_points = 0;
  for (const double M : masses)
    for (const double alpha : {0.0, 0.8, 1.0})
      for (const Vec2 u : {Vec2{{0.0, 0.0}}, Vec2{{0.3, -0.2}}})
      {
        const auto                        p   = parameters(M, alpha, u);
        const auto                        gas = gas_state(p);
        const CollisionKernel<2>          W(p, gas);
        const KramersMoyalCoefficients<2> km(p, gas);
        for (const Vec2 &V : velocities(p))
        {
          const auto exact = km(V);
          const auto quad  = quadrature_moments(W, p, gas, V);
          ++n_points;
          const double er = std::abs(quad.rate / exact.rate - 1);
          const double e2 = relative_error(quad.D2, exact.D2);
          e_rate[M].update(er);
          e_d2[M].update(e2);
          EXPECT_LT(er, 1e-10)
              << "M=" << M << " alpha=" << alpha << " V=" << V[0] << "," << V[1];
          EXPECT_LT(e2, 1e-10)
              << "M=" << M << " alpha=" << alpha << " V=" << V[0] << "," << V[1];
          if (norm(exact.D1) > 0)
          {
            const double e1 = relative_error(quad.D1, exact.D1);
            e_d1[M].update(e1);
            EXPECT_LT(e1, 1e-10)
                << "M=" << M << " alpha=" << alpha << " V=" << V[0] << "," << V[1];
          }
          else
            // V = u: D1 = 0 exactly; the quadrature's is round-off on the scale
            // k sigma r.
            EXPECT_LT(norm(quad.D1), 1e-14 * W.jump_factor() * W.sigma() * exact.rate);
        }
      }
  std::cout << std::setprecision(3) << "moments of W vs Kramers-Moyal over " << n_points
            << " points, max relative error per M:\n";
  for (const double M : masses)
    std::cout << "  M = " << M << ": rate " << e_rate[M].value << ", D1 "
              << e_d1[M].value << ", D2 " << e_d2[M].value << "\n";
}

TEST(CollisionKernel, WrongJumpFactorIsDetected)
{
  // The moment test has the power to see a wrong k: a kernel built with k 1% too
  // large (through M, which enters nothing else) must miss D1 by ~1% and D2 by
  // ~2%. The rate cannot see it: W = W_max(k) f(q/k) with W_max ~ 1/k^2, so
  // int W d^2D does not depend on k. The rate checks chi, sigma and the shape.
  const auto                        p   = parameters(5.0, 0.8, {{0.3, -0.2}});
  const auto                        gas = gas_state(p);
  const KramersMoyalCoefficients<2> km(p, gas);
  auto                              p_wrong = p;
  p_wrong.intruder_mass = (p.intruder_mass + p.gas_mass) / 1.01 - p.gas_mass;
  const CollisionKernel<2> W_wrong(p_wrong, gas);
  ASSERT_NEAR(W_wrong.jump_factor() / jump_factor(p), 1.01, 1e-14);
  const Vec2 V{{0.3 + 0.5, -0.2 + 0.4}};
  const auto exact = km(V);
  const auto quad  = quadrature_moments(W_wrong, p, gas, V);
  EXPECT_LT(std::abs(quad.rate / exact.rate - 1), 1e-10);
  // Far outside the 1e-10 of the moment test...
  EXPECT_GT(relative_error(quad.D1, exact.D1), 1e-3);
  EXPECT_GT(relative_error(quad.D2, exact.D2), 1e-3);
  // ...and by exactly the factors k'/k and (k'/k)^2.
  Vec2 D1_scaled;
  Mat2 D2_scaled;
  for (unsigned int i = 0; i < 2; ++i)
  {
    D1_scaled[i] = 1.01 * exact.D1[i];
    for (unsigned int j = 0; j < 2; ++j)
      D2_scaled[i][j] = 1.01 * 1.01 * exact.D2[i][j];
  }
  EXPECT_LT(relative_error(quad.D1, D1_scaled), 1e-10);
  EXPECT_LT(relative_error(quad.D2, D2_scaled), 1e-10);
}

TEST(CollisionKernel, IsTheLineIntegralOfTheGasDensity)
{
  // The derivation's step, pointwise: for D = -k a s (s = -D/q, a = q/k),
  //   W = (chi/k^2) int dv p(v) delta(v.s - (V.s - a)),
  // the 2D Gaussian integrated along the line v.s = V.s - a, here by
  // Gauss-Legendre panels over +-14 sigma about the foot of u on the line.
  const GaussLegendre gl(20);
  MaxError            err;
  for (const double M : {0.5, 5.0, 1e4})
  {
    const auto               p   = parameters(M, 0.8, {{0.3, -0.2}});
    const auto               gas = gas_state(p);
    const CollisionKernel<2> W(p, gas);
    const double k = jump_factor(p), sigma = std::sqrt(gas.T_g / p.gas_mass);
    const Vec2   u = p.gas_mean<2>();
    for (const Vec2 c : {Vec2{{0.0, 0.0}}, Vec2{{0.4, 0.9}}, Vec2{{-6.0, 2.5}}})
      for (const double a_over_sigma : {1e-9, 0.3, 1.0, 2.5, 7.0})
        for (const double angle : {0.1, 1.7, 3.9, 5.5})
        {
          const Vec2   V{{u[0] + c[0] * sigma, u[1] + c[1] * sigma}};
          const double q = k * a_over_sigma * sigma;
          const Vec2   D{{q * std::cos(angle), q * std::sin(angle)}};
          const Vec2   s{{-std::cos(angle), -std::sin(angle)}};
          const Vec2   s_perp{{-s[1], s[0]}};
          // Points on the line: v = (V.s - a) s + t s_perp.
          const double v_s  = V[0] * s[0] + V[1] * s[1] - a_over_sigma * sigma;
          const double t0   = u[0] * s_perp[0] + u[1] * s_perp[1];
          double       line = 0;
          const double h    = sigma;
          for (int panel = -14; panel < 14; ++panel)
            for (unsigned int g = 0; g < gl.x.size(); ++g)
            {
              const double t  = t0 + h * (panel + 0.5 * (1 + gl.x[g]));
              const double wx = v_s * s[0] + t * s_perp[0] - u[0];
              const double wy = v_s * s[1] + t * s_perp[1] - u[1];
              line += 0.5 * h * gl.w[g] *
                      std::exp(-(wx * wx + wy * wy) / (2 * sigma * sigma)) /
                      (2 * M_PI * sigma * sigma);
            }
          const double expected = gas.chi / (k * k) * line;
          const double value    = W.rate_density(V, D);
          // Only where the exponent leaves significant digits to compare.
          if (expected > 1e-250)
          {
            // Relative error of exp(-x) is ~ x ulp: allow for the exponent.
            const double x = -std::log(expected / W.max_rate_density());
            err.update(std::abs(value / expected - 1) / (1 + x));
            EXPECT_NEAR(value / expected, 1.0, 1e-14 * (1 + x))
                << "M=" << M << " c=" << c[0] << "," << c[1] << " a=" << a_over_sigma;
          }
        }
  }
  std::cout << "W vs line integral of the gas density: max relative error/(1 + "
               "exponent) "
            << err.value << "\n";
}

TEST(CollisionKernel, ZeroJumpIsTheDirectionalAverage)
{
  // At D = 0 W has no limit; the kernel returns the average over directions of
  // the limits along them, W_max e^{-y} I0(y), y = |c|^2/(4 sigma^2). Check it by
  // the trapezoidal rule (spectral) over the polar form at q = 0, and that the
  // Cartesian form approaches the polar limit along rays down to subnormal q.
  const auto               p   = parameters(25.0, 0.8, {{0.3, -0.2}});
  const auto               gas = gas_state(p);
  const CollisionKernel<2> W(p, gas);
  const double             sigma = W.sigma();
  for (const double x : {0.0, 1e-5, 0.3, 2.0, 10.0, 40.0})
  {
    const Vec2         V{{0.3 + x * sigma * 0.6, -0.2 - x * sigma * 0.8}};
    const unsigned int n   = 2000;
    double             avg = 0;
    for (unsigned int t = 0; t < n; ++t)
      avg += W.rate_density_polar(V, 0.0, 2 * M_PI * (t + 0.5) / n) / n;
    EXPECT_NEAR(W.rate_density(V, {{0.0, 0.0}}) / avg, 1.0, 1e-13) << "x=" << x;
    for (const double angle : {0.3, 2.0, 4.4})
      for (const double q : {1e-30 * W.jump_factor() * sigma, 1e-200, 1e-300, 1e-310})
      {
        const double limit = W.rate_density_polar(V, 0.0, angle);
        if (limit < 1e-290 * W.max_rate_density())
          continue; // underflows along this ray
        const double ray =
            W.rate_density(V, {{q * std::cos(angle), q * std::sin(angle)}});
        // The exponent x^2 cos^2(phi)/2 turns a direction error d into a relative
        // error <= x^2 d/2: d ~ 1e-16 from D/|D|, and for subnormal components
        // their spacing 4.9e-324 over their size.
        const double d =
            2e-16 + (q < 1e-300 ? 4.9e-324 / (q * std::min(std::abs(std::cos(angle)),
                                                           std::abs(std::sin(angle))))
                                : 0.0);
        EXPECT_NEAR(ray / limit, 1.0, 1e-15 + x * x * d)
            << "x=" << x << " q=" << q << " angle=" << angle;
      }
  }
  // The exact subnormal diagonal: (5e-324, 5e-324) is the 45 degree direction.
  const Vec2 V{{0.3 + 2 * sigma, -0.2 + 0.5 * sigma}};
  EXPECT_NEAR(W.rate_density(V, {{4.9e-324, 4.9e-324}}) /
                  W.rate_density_polar(V, 0.0, 0.25 * M_PI),
              1.0,
              1e-15);
}

TEST(CollisionKernel, Symmetries)
{
  // W depends on V only through c = V - u: the kernel for u != 0 at V is the
  // kernel for u = 0 at V - u (to the bit: both form the same c). For u = 0 it
  // is invariant under a rotation of V and D together. It never exceeds W_max,
  // and the polar and Cartesian forms agree.
  const Vec2 u{{0.3, -0.2}};
  for (const double M : {0.5, 25.0})
  {
    const auto               p_u = parameters(M, 0.8, u);
    const auto               p_0 = parameters(M, 0.8);
    const auto               gas = gas_state(p_u);
    const CollisionKernel<2> W_u(p_u, gas), W_0(p_0, gas);
    const double             l = W_u.jump_factor() * W_u.sigma();
    for (const Vec2 V : {Vec2{{0.1, 0.4}}, Vec2{{-2.0, 1.3}}, Vec2{{7.0, -3.0}}})
      for (const Vec2 D_over_l :
           {Vec2{{0.2, -0.1}}, Vec2{{-1.5, 2.0}}, Vec2{{4.0, 0.3}}})
      {
        const Vec2 D{{D_over_l[0] * l, D_over_l[1] * l}};
        const Vec2 c{{V[0] - u[0], V[1] - u[1]}};
        EXPECT_EQ(W_u.rate_density(V, D), W_0.rate_density(c, D));
        const double rotation = 1.234;
        const double cr = std::cos(rotation), sr = std::sin(rotation);
        const Vec2   Rc{{cr * c[0] - sr * c[1], sr * c[0] + cr * c[1]}};
        const Vec2   RD{{cr * D[0] - sr * D[1], sr * D[0] + cr * D[1]}};
        // Relative error of exp(-e) is ~ e ulp: allow for the exponent e.
        const double value    = W_0.rate_density(c, D);
        const double exponent = -std::log(value / W_0.max_rate_density());
        const double tol      = 1e-15 * (1 + exponent);
        EXPECT_NEAR(W_0.rate_density(Rc, RD) / value, 1.0, tol);
        EXPECT_LE(W_u.rate_density(V, D), W_u.max_rate_density());
        EXPECT_NEAR(W_u.rate_density_polar(V, norm(D), std::atan2(D[1], D[0])) /
                        W_u.rate_density(V, D),
                    1.0,
                    tol);
      }
  }
}

TEST(CollisionKernel, ReachBoundsTheTail)
{
  // The fraction of r(V) beyond reach(V, n) = k(|c| + n sigma), by the same
  // polar quadrature over q/(k sigma) in [|c|/sigma + n, |c|/sigma + n + 14],
  // must stay below reach_tail_bound(n) = e^{-n^2/2} + pi Q(n) for every V; at
  // c = 0 the fraction is e^{-n^2/2} exactly (the bound is nearly tight there).
  // n = 8 leaves < 1.5e-14 of r.
  //
  // The reach has to grow with |c|: W never decays along the circle
  // q = -k c.D_hat; its far point, the head-on jump D = -k c, has W = W_max.
  MaxError worst_ratio; // fraction/bound
  for (const double M : {0.5, 25.0, 1e4})
  {
    const auto                        p   = parameters(M, 0.8, {{0.3, -0.2}});
    const auto                        gas = gas_state(p);
    const CollisionKernel<2>          W(p, gas);
    const KramersMoyalCoefficients<2> km(p, gas);
    const double                      sigma = W.sigma(), k = jump_factor(p);
    for (const double x : {0.0, 0.5, 2.0, 8.0, 40.0})
    {
      const Vec2 V{{0.3 + x * sigma * std::cos(2.2), -0.2 + x * sigma * std::sin(2.2)}};
      EXPECT_NEAR(W.reach(V, 8.0) / (k * (x + 8.0) * sigma), 1.0, 1e-14);
      const Vec2 head_on{{-k * (V[0] - 0.3), -k * (V[1] + 0.2)}};
      EXPECT_NEAR(W.rate_density(V, head_on) / W.max_rate_density(), 1.0, 1e-12);
      for (const double n : {3.0, 5.0, 8.0})
      {
        const double a0 = W.reach(V, n) / (k * sigma);
        const auto   tail =
            quadrature_moments(W, V, p.gas_mean<2>(), k, sigma, a0, a0 + 14.0);
        const double fraction = tail.rate / km.collision_rate(V);
        const double bound    = CollisionKernel<2>::reach_tail_bound(n);
        worst_ratio.update(fraction / bound);
        EXPECT_LT(fraction, bound) << "M=" << M << " x=" << x << " n=" << n;
        if (x == 0.0)
        {
          EXPECT_NEAR(fraction / std::exp(-0.5 * n * n), 1.0, 1e-10);
        }
        if (n == 8.0)
        {
          EXPECT_LT(fraction, 1.5e-14);
          if (M == 25.0)
            std::cout << "fraction of r beyond reach(V, 8) at |c| = " << x
                      << " sigma: " << fraction << "\n";
        }
      }
    }
  }
  EXPECT_LT(CollisionKernel<2>::reach_tail_bound(8.0), 1.5e-14);
  std::cout << "tail beyond reach: worst fraction/bound " << worst_ratio.value << "\n";
}

TEST(CollisionKernel, RejectsOtherDimensions)
{
  auto p      = parameters(10.0);
  p.dimension = 3;
  EXPECT_THROW(CollisionKernel<2>(p, gas_state(parameters(10.0))),
               std::invalid_argument);
}
