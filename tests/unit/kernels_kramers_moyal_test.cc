// Kernel tests for the exact Kramers-Moyal coefficients of a Gaussian gas (d = 2).
//
// The test of record is an independent computation: the jump-moment integrals
//   r  = chi  int dv int ds (g.s)_+ p(v),
//   D1 = chi  int dv int ds (g.s)_+ (-k (g.s) s) p(v),
//   D2 = chi/2 int dv int ds (g.s)_+ k^2 (g.s)^2 s s^T p(v),     g = V - v,
// done by numerical quadrature, not from the closed forms. The s-integrals are the
// exact 2D identities of docs/physics.md (checked numerically below); the remaining
// v-integral is done in polar coordinates about v = V (w = v - V, |g| = |w|), with
// Gauss-Legendre panels in |w| and the trapezoidal rule in the angle (periodic
// and analytic, so it converges exponentially). Everything else checks limits:
// c = 0, large c, large M, the zero-flux tail, and the collision frequency over a
// Gaussian intruder.
#include "kernels/gas.h"
#include "kernels/kramers_moyal.h"
#include "kernels/langevin.h"

#include <gsl/gsl_integration.h>
#include <gsl/gsl_sf_hyperg.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <vector>

using namespace granbath::kernels;

namespace
{
  PhysicalParameters
  parameters(const double M, const Vec2 &u = {{0.0, 0.0}})
  {
    PhysicalParameters p; // the paper's Fig. 1 setting
    p.intruder_mass     = M;
    p.gas_mean_velocity = {{u[0], u[1], 0.0}};
    return p;
  }

  double
  norm(const Vec2 &a)
  {
    return std::hypot(a[0], a[1]);
  }

  double
  distance(const Vec2 &a, const Vec2 &b)
  {
    return std::hypot(a[0] - b[0], a[1] - b[1]);
  }

  double
  frobenius(const Mat2 &a)
  {
    return std::sqrt(a[0][0] * a[0][0] + a[0][1] * a[0][1] + a[1][0] * a[1][0] +
                     a[1][1] * a[1][1]);
  }

  double
  distance(const Mat2 &a, const Mat2 &b)
  {
    Mat2 d;
    for (unsigned int i = 0; i < 2; ++i)
      for (unsigned int j = 0; j < 2; ++j)
        d[i][j] = a[i][j] - b[i][j];
    return frobenius(d);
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

  /// Averages over the Gaussian gas of the quantities the s-integrals leave.
  struct GasAverages
  {
    double abs_g    = 0;  ///< E|g|
    Vec2   abs_g_g  = {}; ///< E[|g| g]
    double abs_g3   = 0;  ///< E|g|^3
    Mat2   abs_g_gg = {}; ///< E[|g| g g^T]
    /// d/dV_j E[|g|^3 delta_ij + 3 |g| g_i g_j], differentiated under the
    /// integral sign: at fixed w = v - V only the density depends on V, and
    /// d p(V + w)/dV_j = -(c + w)_j/sigma^2 p.
    Vec2 d_hessian = {};
  };

  struct QuadratureControl
  {
    double       panel_width = 0.5;  ///< radial panel width in units of sigma
    unsigned int n_gauss     = 20;   ///< Gauss-Legendre points per panel
    double       theta_scale = 1.0;  ///< multiplies the angular point count
    double       cutoff      = 14.0; ///< radial range c +- cutoff sigma
  };

  /// Polar quadrature about w = 0 of the Gaussian density
  /// p = exp(-|c + w|^2/(2 sigma^2))/(2 pi sigma^2), c = V - u. The angular
  /// integrand has Fourier coefficients ~ exp(-n^2/(2z)), z = |w| c/sigma^2, and the
  /// N-point trapezoidal rule is exact below mode N, so N = sqrt(80 z) + 24 reaches
  /// round-off (the +24 covers the trigonometric prefactors of degree <= 4).
  GasAverages
  gas_averages(const Vec2 &c, const double sigma, const QuadratureControl &control = {})
  {
    const GaussLegendre gl(control.n_gauss);
    const double        c_norm   = norm(c);
    const double        rho_min  = std::max(0.0, c_norm - control.cutoff * sigma);
    const double        rho_max  = c_norm + control.cutoff * sigma;
    const unsigned int  n_panels = static_cast<unsigned int>(
        std::ceil((rho_max - rho_min) / (control.panel_width * sigma)));
    const double h      = (rho_max - rho_min) / n_panels;
    const double s2     = sigma * sigma;
    const double norm_p = 1.0 / (2.0 * M_PI * s2);

    GasAverages a;
    for (unsigned int panel = 0; panel < n_panels; ++panel)
      for (unsigned int q = 0; q < control.n_gauss; ++q)
      {
        const double       rho     = rho_min + h * (panel + 0.5 * (1.0 + gl.x[q]));
        const double       w_rho   = 0.5 * h * gl.w[q] * rho; // includes the Jacobian
        const double       z       = rho * c_norm / s2;
        const unsigned int n_theta = static_cast<unsigned int>(
            std::ceil(control.theta_scale * (std::sqrt(80.0 * z) + 24.0)));
        const double w_theta = 2.0 * M_PI / n_theta;
        for (unsigned int t = 0; t < n_theta; ++t)
        {
          const double theta = t * w_theta;
          const double wx = rho * std::cos(theta), wy = rho * std::sin(theta);
          const double vx = c[0] + wx, vy = c[1] + wy; // v - u
          const double weight =
              w_rho * w_theta * norm_p * std::exp(-(vx * vx + vy * vy) / (2 * s2));
          const Vec2 g{{-wx, -wy}};
          const Vec2 gas{{vx, vy}};
          a.abs_g += weight * rho;
          a.abs_g3 += weight * rho * rho * rho;
          for (unsigned int i = 0; i < 2; ++i)
          {
            a.abs_g_g[i] += weight * rho * g[i];
            double hessian_dot = 0;
            for (unsigned int j = 0; j < 2; ++j)
            {
              const double h_ij =
                  (i == j ? rho * rho * rho : 0.0) + 3.0 * rho * g[i] * g[j];
              a.abs_g_gg[i][j] += weight * rho * g[i] * g[j];
              hessian_dot += h_ij * (-gas[j] / s2);
            }
            a.d_hessian[i] += weight * hessian_dot;
          }
        }
      }
    return a;
  }

  /// The jump moments from the averages, with the s-integrals of docs/physics.md.
  JumpMoments<2>
  quadrature_moments(const PhysicalParameters &p,
                     const GasState           &gas,
                     const Vec2               &V,
                     const QuadratureControl  &control = {})
  {
    const double sigma = std::sqrt(gas.T_g / p.gas_mass);
    const double k =
        (1.0 + p.restitution) * p.gas_mass / (p.intruder_mass + p.gas_mass);
    const Vec2        c{{V[0] - p.gas_mean_velocity[0], V[1] - p.gas_mean_velocity[1]}};
    const GasAverages a = gas_averages(c, sigma, control);

    JumpMoments<2> m{};
    m.rate = 2.0 * gas.chi * a.abs_g;
    for (unsigned int i = 0; i < 2; ++i)
    {
      m.D1[i]     = -4.0 / 3.0 * k * gas.chi * a.abs_g_g[i];
      m.div_D2[i] = 2.0 / 15.0 * k * k * gas.chi * a.d_hessian[i];
      for (unsigned int j = 0; j < 2; ++j)
        m.D2[i][j] = 2.0 / 15.0 * k * k * gas.chi *
                     ((i == j ? a.abs_g3 : 0.0) + 3.0 * a.abs_g_gg[i][j]);
    }
    return m;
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
} // namespace

TEST(KramersMoyalQuadrature, AngularIdentities)
{
  // int ds (g.s)_+ = 2|g|, int ds (g.s)_+^2 s = (4/3)|g| g,
  // int ds (g.s)_+^3 s s^T = (4/15)|g|^3 I + (4/5)|g| g g^T, by Gauss-Legendre over
  // the half circle g.s > 0 (the integrand is analytic there; the kink is at the
  // end points).
  const GaussLegendre gl(40);
  for (const Vec2 g : {Vec2{{1.0, 0.0}}, Vec2{{-0.3, 2.2}}, Vec2{{0.7, -0.45}}})
  {
    const double gn = norm(g), theta_g = std::atan2(g[1], g[0]);
    double       i0 = 0;
    Vec2         i1{};
    Mat2         i2{};
    for (unsigned int q = 0; q < gl.x.size(); ++q)
    {
      const double theta = theta_g + 0.5 * M_PI * gl.x[q];
      const double w     = 0.5 * M_PI * gl.w[q];
      const Vec2   s{{std::cos(theta), std::sin(theta)}};
      const double gs = g[0] * s[0] + g[1] * s[1];
      i0 += w * gs;
      for (unsigned int i = 0; i < 2; ++i)
      {
        i1[i] += w * gs * gs * s[i];
        for (unsigned int j = 0; j < 2; ++j)
          i2[i][j] += w * gs * gs * gs * s[i] * s[j];
      }
    }
    EXPECT_NEAR(i0 / (2 * gn), 1.0, 1e-15);
    const Vec2 e1{{4.0 / 3.0 * gn * g[0], 4.0 / 3.0 * gn * g[1]}};
    EXPECT_LT(distance(i1, e1), 1e-15 * norm(e1));
    Mat2 e2;
    for (unsigned int i = 0; i < 2; ++i)
      for (unsigned int j = 0; j < 2; ++j)
        e2[i][j] = (i == j ? 4.0 / 15.0 * gn * gn * gn : 0.0) + 0.8 * gn * g[i] * g[j];
    EXPECT_LT(distance(i2, e2), 1e-15 * frobenius(e2));
  }
}

TEST(KramersMoyalQuadrature, IsConverged)
{
  // The reference quadrature against itself with finer panels, more Gauss points,
  // 1.5x the angular points and a wider cutoff: its own error is far below the
  // 1e-10 the kernels are tested to.
  const auto        p     = parameters(1.0);
  const auto        gas   = gas_state(p);
  const double      sigma = std::sqrt(gas.T_g / p.gas_mass);
  QuadratureControl fine;
  fine.panel_width = 0.3;
  fine.n_gauss     = 24;
  fine.theta_scale = 1.5;
  fine.cutoff      = 16.0;
  MaxError err;
  for (const double c_over_sigma : {0.0, 0.01, 1.0, 4.0, 12.5})
  {
    const Vec2 V{{0.6 * c_over_sigma * sigma, -0.8 * c_over_sigma * sigma}};
    const auto a = quadrature_moments(p, gas, V);
    const auto b = quadrature_moments(p, gas, V, fine);
    err.update(std::abs(a.rate / b.rate - 1));
    err.update(distance(a.D2, b.D2) / frobenius(b.D2));
    if (c_over_sigma > 0)
    {
      err.update(distance(a.D1, b.D1) / norm(b.D1));
      err.update(distance(a.div_D2, b.div_D2) / norm(b.div_D2));
    }
  }
  std::cout << "quadrature self-convergence (max relative change): " << err.value
            << "\n";
  EXPECT_LT(err.value, 1e-13);
}

TEST(KramersMoyal, MatchesQuadrature)
{
  // M from a light intruder to the Langevin limit, |V| from 0 to 12 intruder
  // thermal speeds sqrt(T_tr/M) (Langevin T_tr), four directions, u = 0 and u != 0.
  MaxError     e_rate, e_d1, e_d2, e_div;
  unsigned int n_points = 0;
  for (const double M : {1.0, 2.0, 5.0, 25.0, 100.0, 1e4})
    for (const Vec2 u : {Vec2{{0.0, 0.0}}, Vec2{{0.3, -0.2}}})
    {
      const auto                        p   = parameters(M, u);
      const auto                        gas = gas_state(p);
      const KramersMoyalCoefficients<2> km(p, gas);
      const double v_th = std::sqrt(langevin_theory(p, gas, true, true).T_tr / M);
      for (const double v : {0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 12.0})
        for (const double angle : {0.0, 0.7, 2.3, -1.9})
        {
          if (v == 0.0 && angle != 0.0)
            continue;
          const Vec2 V{{v * v_th * std::cos(angle), v * v_th * std::sin(angle)}};
          const auto exact = km(V);
          const auto quad  = quadrature_moments(p, gas, V);
          ++n_points;
          EXPECT_EQ(km.collision_rate(V), exact.rate);
          const double c  = distance(V, u);
          const double er = std::abs(exact.rate / quad.rate - 1);
          const double e2 = distance(exact.D2, quad.D2) / frobenius(quad.D2);
          e_rate.update(er);
          e_d2.update(e2);
          EXPECT_LT(er, 1e-10) << "M=" << M << " V=" << V[0] << "," << V[1];
          EXPECT_LT(e2, 1e-10) << "M=" << M << " V=" << V[0] << "," << V[1];
          if (c > 0)
          {
            const double e1 = distance(exact.D1, quad.D1) / norm(quad.D1);
            const double ed = distance(exact.div_D2, quad.div_D2) / norm(quad.div_D2);
            e_d1.update(e1);
            e_div.update(ed);
            EXPECT_LT(e1, 1e-10) << "M=" << M << " V=" << V[0] << "," << V[1];
            EXPECT_LT(ed, 1e-10) << "M=" << M << " V=" << V[0] << "," << V[1];
          }
          else
          {
            // c = 0: the kernel's D1 and div D2 vanish exactly; the
            // quadrature's are round-off on the scale k chi sigma^2.
            const double k = km.jump_factor();
            EXPECT_EQ(norm(exact.D1), 0.0);
            EXPECT_EQ(norm(exact.div_D2), 0.0);
            EXPECT_LT(norm(quad.D1), 1e-14 * k * gas.chi * gas.T_g);
          }
        }
    }
  std::cout << std::setprecision(3) << "exact vs quadrature over " << n_points
            << " velocities, max relative error: rate " << e_rate.value << ", D1 "
            << e_d1.value << ", D2 " << e_d2.value << ", div D2 " << e_div.value
            << "\n";
}

TEST(KramersMoyal, ValuesAtZeroRelativeVelocity)
{
  // At c = 0, D2 = (2/15) k^2 chi E[|w|^3 I + 3|w| w w^T] = (1/3) k^2 chi E|w|^3 I,
  // and |w| is Rayleigh: E|w|^3 = (2 sigma^2)^{3/2} Gamma(5/2).
  for (const double M : {1.0, 100.0})
  {
    const auto                        p   = parameters(M, {{0.3, -0.2}});
    const auto                        gas = gas_state(p);
    const KramersMoyalCoefficients<2> km(p, gas);
    const double                      sigma = std::sqrt(gas.T_g / p.gas_mass);
    const double                      k     = km.jump_factor();
    const double                      expected =
        k * k * gas.chi / 3.0 * std::pow(2 * sigma * sigma, 1.5) * std::tgamma(2.5);
    const auto m = km(p.gas_mean<2>());
    EXPECT_EQ(m.D1[0], 0.0);
    EXPECT_EQ(m.D1[1], 0.0);
    EXPECT_EQ(m.D2[0][1], 0.0);
    EXPECT_EQ(m.D2[1][0], 0.0);
    EXPECT_NEAR(m.D2[0][0] / expected, 1.0, 1e-15);
    EXPECT_NEAR(m.D2[1][1] / expected, 1.0, 1e-15);
    EXPECT_NEAR(km.diffusion_parallel(0.0) / expected, 1.0, 1e-15);
    EXPECT_NEAR(km.diffusion_perpendicular(0.0) / expected, 1.0, 1e-15);
    // Rate: 2 chi E|w| = 2 chi sigma sqrt(pi/2).
    EXPECT_NEAR(m.rate / (2 * gas.chi * sigma * std::sqrt(M_PI / 2)), 1.0, 1e-15);
    // Subnormal y = c^2/(4 sigma^2): no GSL underflow error, D2 -> isotropic.
    // (u = 0 here: 0.3 + 1e-160 would round to 0.3.)
    const KramersMoyalCoefficients<2> km0(parameters(M), gas);
    const auto                        tiny = km0({{1e-160 * sigma, 0.0}});
    EXPECT_NEAR(tiny.D2[0][0] / expected, 1.0, 1e-15);
    EXPECT_TRUE(std::isfinite(tiny.D1[0]) && tiny.D1[0] < 0.0);
    // The exact jump factor, not the large-mass (1+alpha) eps^2.
    EXPECT_DOUBLE_EQ(k, 1.8 * 1.0 / (M + 1.0));
  }
}

TEST(KramersMoyal, RadialFunctionsMatchTheVectorForm)
{
  const auto                        p   = parameters(5.0, {{0.3, -0.2}});
  const auto                        gas = gas_state(p);
  const KramersMoyalCoefficients<2> km(p, gas);
  for (const Vec2 V : {Vec2{{0.1, 0.4}}, Vec2{{-2.0, 1.3}}, Vec2{{7.0, -3.0}}})
  {
    const auto   m = km(V);
    const Vec2   c{{V[0] - 0.3, V[1] + 0.2}};
    const double cn = norm(c);
    const Vec2   ch{{c[0] / cn, c[1] / cn}};
    const Vec2   ct{{-ch[1], ch[0]}};
    const double d1_r = m.D1[0] * ch[0] + m.D1[1] * ch[1];
    const double d1_t = m.D1[0] * ct[0] + m.D1[1] * ct[1];
    double       par = 0, perp = 0, mixed = 0;
    for (unsigned int i = 0; i < 2; ++i)
      for (unsigned int j = 0; j < 2; ++j)
      {
        par += ch[i] * m.D2[i][j] * ch[j];
        perp += ct[i] * m.D2[i][j] * ct[j];
        mixed += ch[i] * m.D2[i][j] * ct[j];
      }
    EXPECT_NEAR(d1_r / km.drift_radial(cn), 1.0, 1e-14);
    EXPECT_LT(std::abs(d1_t), 1e-15 * std::abs(d1_r));
    EXPECT_NEAR(par / km.diffusion_parallel(cn), 1.0, 1e-14);
    EXPECT_NEAR(perp / km.diffusion_perpendicular(cn), 1.0, 1e-14);
    EXPECT_LT(std::abs(mixed), 1e-14 * par);
    EXPECT_EQ(m.D2[0][1], m.D2[1][0]);
    EXPECT_NEAR((km.diffusion_parallel(cn) - km.diffusion_perpendicular(cn)) /
                    (cn * cn * km.diffusion_anisotropy(cn)),
                1.0,
                1e-13);
  }
}

TEST(KramersMoyal, AnisotropySeriesAndClosedForm)
{
  // b = (Dpar - Dperp)/c^2 in units of (3/4)K/sigma^2 is 1F1(-1/2; 3; -2y). The
  // reference is the same series summed in long double (64-bit mantissa); the
  // closed form is independent mathematics (the paper's D2_xy/(c_x c_y)).
  // Measure each branch's relative error on a grid around the switch.
  const auto reference = [](const long double y)
  {
    const long double z    = -2.0L * y;
    long double       term = 1.0L, sum = 1.0L;
    for (unsigned int n = 0; n < 400; ++n)
    {
      term *= (n - 0.5L) * z / ((n + 3.0L) * (n + 1.0L));
      sum += term;
      if (std::abs(term) < 1e-22L * std::abs(sum))
        break;
    }
    return sum;
  };
  const double y_s          = internal::anisotropy_series_switch;
  double       series_below = 0, closed_above = 0, series_above = 0, closed_below = 0,
         gsl_error = 0;
  for (double y = 1e-3; y < 4.0; y *= 1.01)
  {
    const long double ref = reference(y);
    const auto        rel = [&](const double x)
    { return static_cast<double>(std::abs(x / ref - 1.0L)); };
    const double es = rel(internal::anisotropy_shape_series(y));
    const double ec = rel(internal::anisotropy_shape_closed_form(y));
    if (y < y_s)
    {
      series_below = std::max(series_below, es);
      closed_below = std::max(closed_below, ec);
    }
    else
    {
      series_above = std::max(series_above, es);
      closed_above = std::max(closed_above, ec);
    }
    gsl_error = std::max(gsl_error, rel(gsl_sf_hyperg_1F1(-0.5, 3.0, -2.0 * y)));
  }
  std::cout << std::setprecision(3) << "anisotropy shape, max relative error: "
            << "series below switch " << series_below << ", closed form above "
            << closed_above << " (series above " << series_above
            << ", closed form below " << closed_below << ", GSL 1F1 " << gsl_error
            << ")\n";
  // The branches in use.
  EXPECT_LT(series_below, 1e-15);
  EXPECT_LT(closed_above, 1e-14);
  EXPECT_NEAR(internal::anisotropy_shape_series(0.0), 1.0, 0.0);

  // Continuity of the kernel across the switch, on D2 itself.
  const auto                        p   = parameters(2.0);
  const auto                        gas = gas_state(p);
  const KramersMoyalCoefficients<2> km(p, gas);
  const double                      sigma = std::sqrt(gas.T_g / p.gas_mass);
  const double                      c_s   = 2.0 * sigma * std::sqrt(y_s);
  // The two branches at the same argument.
  EXPECT_NEAR(internal::anisotropy_shape_series(y_s) /
                  internal::anisotropy_shape_closed_form(y_s),
              1.0,
              2e-15);
  // The kernel across the switch: f(1+d) - f(1-d) is 2d f' plus any jump; 2d f'
  // is measured on the closed-form side alone as f(1+3d) - f(1+d). d = 1e-10
  // makes the O(d^2) terms negligible against round-off.
  const double d    = 1e-10;
  const auto   f    = [&](const double x) { return km.diffusion_anisotropy(c_s * x); };
  const double jump = (f(1 + d) - f(1 - d)) - (f(1 + 3 * d) - f(1 + d));
  EXPECT_LT(std::abs(jump), 5e-15 * f(1.0));
  const auto D2 = [&](const double x) {
    return km({{0.6 * c_s * x, 0.8 * c_s * x}}).D2;
  };
  const Mat2 lo = D2(1 - d), hi = D2(1 + d), hi3 = D2(1 + 3 * d);
  Mat2       jump_D2;
  for (unsigned int i = 0; i < 2; ++i)
    for (unsigned int j = 0; j < 2; ++j)
      jump_D2[i][j] = (hi[i][j] - lo[i][j]) - (hi3[i][j] - hi[i][j]);
  EXPECT_LT(frobenius(jump_D2), 5e-15 * frobenius(hi));
  std::cout << "jump across the switch: anisotropy " << jump / f(1.0) << ", D2 "
            << frobenius(jump_D2) / frobenius(hi) << " (relative)\n";

  // Far below the switch the closed form still holds (its 1/y is harmless once
  // the scaled I1 is accurate relative to y, which internal::scaled_bessel_i0_i1
  // ensures); the series is what makes y = 0 itself well defined.
  double closed_tiny = 0;
  for (double y = 1e-300; y < 1e-3; y *= 10)
    closed_tiny =
        std::max(closed_tiny,
                 static_cast<double>(std::abs(
                     internal::anisotropy_shape_closed_form(y) / reference(y) - 1.0L)));
  // For contrast, the naive (Dpar - Dperp)/c^2: cancellation ~ 1e-16/y.
  double naive = 0;
  for (const double y : {1e-8, 1e-6, 1e-4, 1e-2})
  {
    const double c = 2 * sigma * std::sqrt(y);
    naive =
        std::max(naive,
                 std::abs((km.diffusion_parallel(c) - km.diffusion_perpendicular(c)) /
                              (c * c * km.diffusion_anisotropy(c)) -
                          1));
  }
  std::cout << "closed form for 1e-300 <= y < 1e-3: max relative error " << closed_tiny
            << "; naive (Dpar - Dperp)/c^2 for 1e-8 <= y <= 1e-2: " << naive << "\n";
  EXPECT_LT(closed_tiny, 1e-15);
}

TEST(KramersMoyal, ScaledBesselFunctions)
{
  // e^{-y} I_n(y) against the power series summed in long double, across the
  // switch between our series (y < 1e-3) and GSL. This also guards against GSL's
  // small-argument I1_scaled, which drops the e^{-y} factor for y < 4e-8.
  double worst = 0;
  for (double y = 1e-12; y < 2.0; y *= 1.05)
  {
    const long double yl = y, e = std::exp(-yl);
    long double       t0 = 1.0L, s0 = 1.0L, t1 = 0.5L * yl, s1 = t1;
    for (unsigned int n = 1; n < 60; ++n)
    {
      t0 *= yl * yl / (4.0L * n * n);
      t1 *= yl * yl / (4.0L * n * (n + 1));
      s0 += t0;
      s1 += t1;
    }
    const auto b = internal::scaled_bessel_i0_i1(y);
    worst        = std::max({worst,
                             static_cast<double>(std::abs(b[0] / (e * s0) - 1.0L)),
                             static_cast<double>(std::abs(b[1] / (e * s1) - 1.0L))});
  }
  std::cout << "scaled Bessel I0, I1 for 1e-12 <= y < 2: max relative error " << worst
            << "\n";
  EXPECT_LT(worst, 1e-15);
}

TEST(KramersMoyal, DivergenceMatchesFiniteDifferences)
{
  // Central differences of the kernel's own D2 with Richardson extrapolation
  // (h and h/2, error O(h^4) ~ 1e-8 of the derivative scale at h = 0.01 sigma)
  // as a second check besides the differentiated quadrature above.
  MaxError err;
  for (const double M : {1.0, 25.0})
  {
    const auto                        p   = parameters(M, {{0.3, -0.2}});
    const auto                        gas = gas_state(p);
    const KramersMoyalCoefficients<2> km(p, gas);
    const double                      sigma = std::sqrt(gas.T_g / p.gas_mass);
    const auto                        fd    = [&](const Vec2 &V, const double h)
    {
      Vec2 d{};
      for (unsigned int j = 0; j < 2; ++j)
      {
        Vec2 plus = V, minus = V;
        plus[j] += h;
        minus[j] -= h;
        const auto mp = km(plus), mm = km(minus);
        for (unsigned int i = 0; i < 2; ++i)
          d[i] += (mp.D2[i][j] - mm.D2[i][j]) / (2 * h);
      }
      return d;
    };
    for (const double c_over_sigma : {0.05, 0.7, 1.41, 3.0, 9.0, 30.0})
      for (const double angle : {0.4, 2.9})
      {
        const Vec2   V{{0.3 + c_over_sigma * sigma * std::cos(angle),
                        -0.2 + c_over_sigma * sigma * std::sin(angle)}};
        const double h  = 0.01 * sigma;
        const Vec2   d1 = fd(V, h), d2 = fd(V, 0.5 * h);
        const Vec2   richardson{{(4 * d2[0] - d1[0]) / 3, (4 * d2[1] - d1[1]) / 3}};
        const auto   exact = km(V).div_D2;
        err.update(distance(richardson, exact) / norm(exact));
      }
  }
  std::cout << "div D2 vs Richardson finite differences, max relative error: "
            << err.value << "\n";
  EXPECT_LT(err.value, 1e-8);
}

TEST(KramersMoyal, LargeVelocityAsymptotics)
{
  // For c >> sigma, independently of the Bessel closed forms: the moments of the
  // non-central 2D Gaussian are E|c - w|^n = (2 sigma^2)^{n/2} Gamma(1+n/2)
  // 1F1(-n/2; 1; -x), x = c^2/(2 sigma^2), whose large-x series gives, with
  // s = sigma^2/c^2,
  //   E|g|^n = c^n [1 + n^2 s/2 + n^2 (n-2)^2 s^2/8 + O(s^3)].
  // Then r = 2 chi E|g|; D1 = -(4/9) k chi grad E|g|^3 (since grad |g|^3 = 3|g|g);
  // D2 = (2/75) k^2 chi Hess E|g|^5 (Hess |g|^5 = 5(|g|^3 I + 3|g| g g^T)), so
  // Dperp = H'/c, Dpar = H'' with H = (2/75) k^2 chi E|g|^5; div D2 = grad(Dpar +
  // Dperp). Term by term:
  //   r      = 2 chi c              [1 + s/2    + s^2/8     ],
  //   D1.c^  = -(4/3) k chi c^2     [1 + 3s/2   - 3 s^2/8   ],
  //   Dpar   = (8/15) k^2 chi c^3   [1 + 15s/4  + 0 s^2     ],
  //   Dperp  = (2/15) k^2 chi c^3   [1 + 15s/2  + 45 s^2/8  ],
  //   divD2.c^ = 2 k^2 chi c^2      [1 + 3s/2   - 3 s^2/8   ],
  // each + O(s^3) with O(1) coefficients. Check: everything finite (no overflow
  // at y = 10^4 and far beyond), (value/leading - 1 - a1 s)/s^2 = a2 + O(s) with
  // |O(s)| <= 20 s, and the leading term alone far out.
  const std::array<double, 5> a1{{0.5, 1.5, 3.75, 7.5, 1.5}};
  const std::array<double, 5> a2{{0.125, -0.375, 0.0, 5.625, -0.375}};
  double                      worst = 0;
  for (const double M : {1.0, 100.0})
  {
    const auto                        p   = parameters(M, {{0.3, -0.2}});
    const auto                        gas = gas_state(p);
    const KramersMoyalCoefficients<2> km(p, gas);
    const double                      sigma = std::sqrt(gas.T_g / p.gas_mass);
    const double                      k = km.jump_factor(), chi = gas.chi;
    for (const double c_over_sigma : {25.0, 50.0, 100.0, 200.0})
    {
      const double c = c_over_sigma * sigma, s = 1 / (c_over_sigma * c_over_sigma);
      const Vec2   ch{{0.8, -0.6}};
      const Vec2   V{{0.3 + c * ch[0], -0.2 + c * ch[1]}};
      const auto   m = km(V);
      for (const double x : {m.rate,
                             m.D1[0],
                             m.D1[1],
                             m.D2[0][0],
                             m.D2[0][1],
                             m.D2[1][1],
                             m.div_D2[0],
                             m.div_D2[1]})
        EXPECT_TRUE(std::isfinite(x));
      const std::array<double, 5> value{{m.rate,
                                         m.D1[0] * ch[0] + m.D1[1] * ch[1],
                                         km.diffusion_parallel(c),
                                         km.diffusion_perpendicular(c),
                                         m.div_D2[0] * ch[0] + m.div_D2[1] * ch[1]}};
      const std::array<double, 5> leading{{2 * chi * c,
                                           -4.0 / 3.0 * k * chi * c * c,
                                           8.0 / 15.0 * k * k * chi * c * c * c,
                                           2.0 / 15.0 * k * k * chi * c * c * c,
                                           2 * k * k * chi * c * c}};
      for (unsigned int q = 0; q < 5; ++q)
      {
        const double second = (value[q] / leading[q] - 1 - a1[q] * s) / (s * s);
        EXPECT_NEAR(second, a2[q], 20 * s)
            << "quantity " << q << " c/sigma=" << c_over_sigma << " M=" << M;
        if (c_over_sigma == 50.0)
          worst = std::max(
              worst,
              std::abs(value[q] / leading[q] / (1 + a1[q] * s + a2[q] * s * s) - 1));
      }
    }
    // Far out: finite and at leading order.
    for (const double c_over_sigma : {1e3, 1e5})
    {
      const double c = c_over_sigma * sigma;
      EXPECT_NEAR(km.diffusion_parallel(c) / (8.0 / 15.0 * k * k * chi * c * c * c),
                  1.0,
                  4 / (c_over_sigma * c_over_sigma));
      EXPECT_NEAR(km.drift_radial(c) / (-4.0 / 3.0 * k * chi * c * c),
                  1.0,
                  2 / (c_over_sigma * c_over_sigma));
      EXPECT_NEAR(km.diffusion_anisotropy(c) / (0.4 * k * k * chi * c), 1.0, 1e-5);
    }
  }
  std::cout << "large c = 50 sigma: max relative deviation from the two-term "
               "expansion "
            << worst << " (s^3 = " << std::pow(50.0, -6) << ")\n";
}

TEST(KramersMoyal, LargeMassExpansion)
{
  // q = V/sqrt(T_g/M) fixed, eps^2 = m/M -> 0 (docs/physics.md, the paper's Eq.
  // (largemass) with the O(eps^2) relative corrections):
  //   D1    = -omega0 (1+alpha) eps^2 V [1 + eps^2 (q^2/8 - 1)],
  //   Dpar  = (omega0/2)(T_g/m)(1+alpha)^2 eps^4 [1 + eps^2 (9 q^2/8 - 2)],
  //   Dperp = same prefactor [1 + eps^2 (3 q^2/8 - 2)].
  // The estimate (ratio - 1)/eps^2 must tend to the coefficient with a remainder
  // shrinking like eps^2, i.e. by 10 per decade of M. (The q values avoid the
  // zeros of the eps^4 coefficients, where the remainder would fall faster.)
  const double alpha = parameters(1.0).restitution;
  for (const double q : {0.5, 1.5, 3.0})
  {
    std::vector<std::array<double, 3>> remainder;
    const std::vector<double>          masses{1e3, 1e4, 1e5, 1e6};
    for (const double M : masses)
    {
      const auto                        p   = parameters(M);
      const auto                        gas = gas_state(p);
      const KramersMoyalCoefficients<2> km(p, gas);
      const double omega0 = langevin_theory(p, gas, true, true).omega0;
      const double eps2   = p.gas_mass / M;
      const double V      = q * std::sqrt(gas.T_g / M);
      const double d1_ref = omega0 * (1 + alpha) * eps2 * V;
      const double d2_ref =
          0.5 * omega0 * gas.T_g / p.gas_mass * (1 + alpha) * (1 + alpha) * eps2 * eps2;
      const auto                  m = km({{V * std::cos(1.0), V * std::sin(1.0)}});
      const std::array<double, 3> ratio{
          {-(m.D1[0] * std::cos(1.0) + m.D1[1] * std::sin(1.0)) / d1_ref,
           km.diffusion_parallel(V) / d2_ref,
           km.diffusion_perpendicular(V) / d2_ref}};
      const std::array<double, 3> coefficient{
          {q * q / 8 - 1, 9 * q * q / 8 - 2, 3 * q * q / 8 - 2}};
      std::array<double, 3> r;
      for (unsigned int i = 0; i < 3; ++i)
        r[i] = (ratio[i] - 1) / eps2 - coefficient[i];
      remainder.push_back(r);
    }
    for (unsigned int i = 0; i < 3; ++i)
    {
      for (unsigned int n = 0; n + 1 < masses.size(); ++n)
        EXPECT_NEAR(remainder[n][i] / remainder[n + 1][i], 10.0, 0.2)
            << "q=" << q << " quantity " << i << " M=" << masses[n];
      // Remainder / eps^2 is the O(1) eps^4 coefficient.
      EXPECT_LT(std::abs(remainder.back()[i]) * masses.back(), 20.0);
      std::cout << "large mass, q = " << q << ", quantity " << i
                << ": remainder/eps^2 = " << remainder.front()[i] * masses.front()
                << " (M = 1e3) ... " << remainder.back()[i] * masses.back()
                << " (M = 1e6)\n";
    }
  }
}

TEST(KramersMoyal, DiffusionTensorIsPositiveDefinite)
{
  // Eigenvalues of the assembled 2x2 D2 (not the radial functions) on a grid of
  // c from 0 to 50 sigma, log-spaced near 0, several M and directions.
  double min_ratio = 1.0, min_ratio_c = 0.0;
  for (const double M : {1.0, 2.0, 5.0, 25.0, 100.0, 1e4})
  {
    const auto                        p   = parameters(M, {{0.3, -0.2}});
    const auto                        gas = gas_state(p);
    const KramersMoyalCoefficients<2> km(p, gas);
    const double                      sigma = std::sqrt(gas.T_g / p.gas_mass);
    std::vector<double>               grid{0.0};
    for (double c = 1e-8; c < 0.1; c *= 1.5)
      grid.push_back(c);
    for (double c = 0.1; c <= 50.0; c += 0.05)
      grid.push_back(c);
    for (const double c_over_sigma : grid)
      for (const double angle : {0.3, 1.9})
      {
        const double c = c_over_sigma * sigma;
        const Vec2   V{{0.3 + c * std::cos(angle), -0.2 + c * std::sin(angle)}};
        const auto   D2         = km(V).D2;
        const double tr         = D2[0][0] + D2[1][1];
        const double det        = D2[0][0] * D2[1][1] - D2[0][1] * D2[1][0];
        const double disc       = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
        const double lambda_max = 0.5 * tr + disc;
        const double lambda_min = det / lambda_max; // no cancellation
        EXPECT_GT(lambda_min, 0.0) << "M=" << M << " c/sigma=" << c_over_sigma;
        EXPECT_GT(km.diffusion_perpendicular(c), 0.0);
        EXPECT_GT(km.diffusion_parallel(c),
                  km.diffusion_perpendicular(c) * (1 - 1e-15));
        const double ratio = lambda_min / lambda_max;
        if (ratio < min_ratio)
        {
          min_ratio   = ratio;
          min_ratio_c = c_over_sigma;
        }
      }
  }
  std::cout << std::setprecision(10)
            << "min eigenvalue ratio Dperp/Dpar over c in [0, 50] sigma: " << min_ratio
            << " at c = " << min_ratio_c << " sigma (large-c limit 1/4)\n";
  EXPECT_GT(min_ratio, 0.25);
}

TEST(KramersMoyal, CollisionFrequencyOverGaussianIntruder)
{
  // docs/physics.md: over a Gaussian P(V) of temperature T_tr (u = 0),
  // omega = int P r dV = chi sqrt(2 pi) sqrt(T_g/m + T_tr/M): the relative
  // velocity of two Gaussians is Gaussian. Radial Gauss-Legendre panels in |V|.
  const GaussLegendre gl(20);
  for (const double M : {1.0, 3.0, 100.0})
  {
    const auto                        p   = parameters(M);
    const auto                        gas = gas_state(p);
    const KramersMoyalCoefficients<2> km(p, gas);
    const double                      T_tr  = langevin_theory(p, gas, true, true).T_tr;
    const double                      s2    = T_tr / M;
    double                            omega = 0;
    const double                      h     = 0.25 * std::sqrt(s2);
    for (unsigned int panel = 0; panel < 80; ++panel)
      for (unsigned int q = 0; q < gl.x.size(); ++q)
      {
        const double V = h * (panel + 0.5 * (1 + gl.x[q]));
        omega += 0.5 * h * gl.w[q] * V / s2 * std::exp(-V * V / (2 * s2)) *
                 km.collision_rate({{V, 0.0}});
      }
    const double expected =
        gas.chi * std::sqrt(2 * M_PI) * std::sqrt(gas.T_g / p.gas_mass + T_tr / M);
    EXPECT_NEAR(omega / expected, 1.0, 1e-14) << "M=" << M;
  }
}

TEST(KramersMoyal, TailExponent)
{
  // Zero radial flux of the KM-2 operator plus the bath (u = 0):
  //   d ln P/dc = (D1_r - (div D2)_r - (gamma_b/M) c)/(Dpar + gamma_b T_b/M^2),
  // integrated with the kernels from 0 to 200 sigma (Gauss-Legendre panels), then
  // the least-squares slope of ln P against ln c on [c1, 2 c1].
  //
  // Tolerance: the local log-log slope is -p + A/c + B/c^2 + O(c^-3) with
  // A = -15 gamma_b/(8 M k^2 chi) (bath drag against the c^3 diffusion) and
  // B = (9p/4) sigma^2 (the gas's next order: D1 (1 + 3s/2), Dpar (1 + 15s/4)).
  // Both are derived in kramers_moyal.h; the tolerance is 1.1 (|A|/c1 + B/c1^2).
  // Without the bath (A = 0) the deviation must also fall by 4 per doubling of c1.
  const GaussLegendre gl(10);
  for (const double M : {1.0, 5.0, 100.0})
    for (const bool bath : {false, true})
    {
      const auto                        p   = parameters(M);
      const auto                        gas = gas_state(p);
      const KramersMoyalCoefficients<2> km(p, gas);
      const double                      sigma   = std::sqrt(gas.T_g / p.gas_mass);
      const double                      gamma_b = bath ? p.bath_drag : 0.0;
      const double                      k       = km.jump_factor();
      const double                      p_exp   = kramers_moyal_tail_exponent(p);
      const auto                        slope   = [&](const double c)
      {
        const auto m = km({{c, 0.0}});
        return (m.D1[0] - m.div_D2[0] - gamma_b / M * c) /
               (m.D2[0][0] + gamma_b * p.bath_temperature / (M * M));
      };
      const double        h        = 0.25 * sigma;
      const unsigned int  n_panels = 800; // 200 sigma
      std::vector<double> c_end(n_panels + 1, 0.0), log_p(n_panels + 1, 0.0);
      for (unsigned int panel = 0; panel < n_panels; ++panel)
      {
        double sum = 0;
        for (unsigned int q = 0; q < gl.x.size(); ++q)
          sum += 0.5 * h * gl.w[q] * slope(h * (panel + 0.5 * (1 + gl.x[q])));
        c_end[panel + 1] = h * (panel + 1);
        log_p[panel + 1] = log_p[panel] + sum;
      }
      // Least-squares slope of values[i] against ln c over the panel ends in
      // [c1, 2 c1].
      const auto fit = [&](const double c1, const auto &value)
      {
        double       sx = 0, sy = 0, sxx = 0, sxy = 0;
        unsigned int n = 0;
        for (unsigned int i = 0; i <= n_panels; ++i)
          if (c_end[i] >= c1 * (1 - 1e-12) && c_end[i] <= 2 * c1 * (1 + 1e-12))
          {
            const double x = std::log(c_end[i]), y = value(i);
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
            ++n;
          }
        return (n * sxy - sx * sy) / (n * sxx - sx * sx);
      };
      const double A = -15.0 * gamma_b / (8.0 * M * k * k * gas.chi);
      const double B = 2.25 * p_exp * sigma * sigma;
      // The same fit applied to the correction's own contribution to ln P,
      // int (A/c + B/c^2) dc/c = -A/c - B/(2c^2).
      const auto predicted = [&](const double c1)
      {
        return fit(c1,
                   [&](const unsigned int i)
                   { return -A / c_end[i] - 0.5 * B / (c_end[i] * c_end[i]); });
      };
      const auto deviation = [&](const double c1)
      { return fit(c1, [&](const unsigned int i) { return log_p[i]; }) + p_exp; };
      const double c1 = 100 * sigma;
      // Bound: the corrections themselves, at the window's near end.
      const double bound = 1.1 * (std::abs(A) / c1 + B / (c1 * c1));
      EXPECT_LT(std::abs(deviation(c1)), bound) << "M=" << M << " bath=" << bath;
      // Sharper: the deviation is the predicted one up to O(c^-3) terms, which
      // are O(sigma^2/c^2) ~ 1e-4 relative to it; allow 1%.
      EXPECT_NEAR(deviation(c1), predicted(c1), 0.01 * std::abs(predicted(c1)))
          << "M=" << M << " bath=" << bath;
      std::cout << std::setprecision(6) << "tail, M = " << M
                << (bath ? ", bath on" : ", bath off") << ": p = " << p_exp
                << ", fitted slope on [100, 200] sigma = " << deviation(c1) - p_exp
                << " (deviation " << deviation(c1) << ", predicted " << predicted(c1)
                << ", bound " << bound << ")\n";
      if (!bath)
      {
        // Without the bath the deviation is B/c^2-like: 4x per halving of c1.
        EXPECT_NEAR(deviation(0.5 * c1) / deviation(c1), 4.0, 0.2) << "M=" << M;
        EXPECT_GT(deviation(c1), 0.0);
      }
    }
}

TEST(KramersMoyal, RejectsOtherDimensions)
{
  auto p      = parameters(10.0);
  p.dimension = 3;
  EXPECT_THROW(KramersMoyalCoefficients<2>(p, gas_state(parameters(10.0))),
               std::invalid_argument);
}
