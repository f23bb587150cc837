// Kernel tests for the exact hard-sphere (d = 3) Kramers-Moyal coefficients.
//
// The test of record is an independent computation: the jump-moment integrals
//   r  = chi   E_v int ds (g.s)_+,
//   D1 = -k chi E_v int ds (g.s)_+^2 s,
//   D2 = k^2 chi/2 E_v int ds (g.s)_+^3 s s^T,      g = V - v,
// with the sphere integrals checked by quadrature over the sphere and the
// gas average done by quadrature in spherical coordinates about V (the
// azimuth analytically: the integrands are axisymmetric about V - u), not
// from the closed forms. Then limits: the non-central moments against their
// 1D radial density, rest, large velocity (the KM-2 tail exponent), large
// mass (the 3D Langevin drag and noise), and the divergence.
#include "kernels/gas.h"
#include "kernels/kramers_moyal.h"
#include "kernels/langevin.h"

#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace granbath::kernels;
using boost::math::quadrature::gauss_kronrod;

namespace
{
  PhysicalParameters
  parameters(const double M, const Vec<3> &u = {{0.0, 0.0, 0.0}})
  {
    PhysicalParameters p;
    p.dimension         = 3;
    p.intruder_mass     = M;
    p.gas_mean_velocity = u;
    return p;
  }

  template <class F>
  double
  integrate(const F &f, const double a, const double b)
  {
    return gauss_kronrod<double, 61>::integrate(f, a, b, 15, 1e-14);
  }

  /// The three sphere integrals at g, by quadrature over the hemisphere
  /// around g (polar angle t to g, azimuth f in a frame (e1, e2) across it,
  /// where (g.s)_+ is smooth): int ds (g.s)_+, the x component of
  /// int ds (g.s)_+^2 s, and the (x, x) and (x, y) entries of
  /// int ds (g.s)_+^3 s s^T.
  std::array<double, 4>
  sphere_integrals(const Vec<3> &g)
  {
    const double n = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    const Vec<3> h{{g[0] / n, g[1] / n, g[2] / n}};
    // e1 across h (h is not along z here), e2 = h x e1.
    const double          l = std::hypot(h[0], h[1]);
    const Vec<3>          e1{{-h[1] / l, h[0] / l, 0.0}};
    const Vec<3>          e2{{h[1] * e1[2] - h[2] * e1[1],
                              h[2] * e1[0] - h[0] * e1[2],
                              h[0] * e1[1] - h[1] * e1[0]}};
    std::array<double, 4> out{};
    for (unsigned int which = 0; which < 4; ++which)
      out[which] = integrate(
          [&](const double t)
          {
            return std::sin(t) * integrate(
                                     [&](const double f)
                                     {
                                       Vec<3> s{};
                                       for (int i = 0; i < 3; ++i)
                                         s[i] = std::cos(t) * h[i] +
                                                std::sin(t) * (std::cos(f) * e1[i] +
                                                               std::sin(f) * e2[i]);
                                       const double a = n * std::cos(t);
                                       switch (which)
                                       {
                                       case 0:
                                         return a;
                                       case 1:
                                         return a * a * s[0];
                                       case 2:
                                         return a * a * a * s[0] * s[0];
                                       default:
                                         return a * a * a * s[0] * s[1];
                                       }
                                     },
                                     0.0,
                                     2 * M_PI);
          },
          0.0,
          M_PI / 2);
    return out;
  }

  struct Moments
  {
    double rate, drift_parallel, D_parallel, D_perpendicular;
  };

  /// r, D1.c_hat, D2 along and across c_hat at |V - u| = c, by quadrature
  /// over w = v - V (g = -w) in spherical coordinates about c_hat, with the
  /// sphere identities pi|g|, (pi/2)|g| g and (pi/12)(|g|^3 I + 3|g| g g^T).
  Moments
  quadrature_moments(const PhysicalParameters &p, const double c)
  {
    const auto   gas   = gas_state(p);
    const double sigma = std::sqrt(gas.T_g / p.gas_mass), k = jump_factor(p);
    const double norm    = std::pow(2 * M_PI * sigma * sigma, -1.5);
    const double reach   = c + 12 * sigma;
    const auto   average = [&](const auto &f)
    {
      return integrate(
          [&](const double rho)
          {
            // In x = cos t, t the angle of w to c_hat: |v - u|^2 = |c + w|^2.
            return integrate(
                [&](const double x)
                {
                  const double d2 = c * c + rho * rho + 2 * c * rho * x;
                  return 2 * M_PI * rho * rho * norm *
                         std::exp(-d2 / (2 * sigma * sigma)) * f(rho, x);
                },
                -1.0,
                1.0);
          },
          0.0,
          reach);
    };
    Moments m{};
    m.rate = M_PI * gas.chi * average([](double rho, double) { return rho; });
    // g.c_hat = -rho x.
    m.drift_parallel = -k * gas.chi * M_PI / 2 *
                       average([](double rho, double x) { return -rho * rho * x; });
    const double pre = k * k * gas.chi / 2 * M_PI / 12;
    m.D_parallel     = pre * average(
                             [](double rho, double x)
                             {
                               const double gp = rho * x;
                               return rho * rho * rho + 3 * rho * gp * gp;
                             });
    // Across c_hat, one component: the azimuthal average of g_x^2 is
    // rho^2 (1 - x^2) / 2.
    m.D_perpendicular =
        pre *
        average([](double rho, double x)
                { return rho * rho * rho + 1.5 * rho * rho * rho * (1 - x * x); });
    return m;
  }
} // namespace

TEST(KramersMoyal3D, SphereIdentities)
{
  const Vec<3> g{{0.3, -1.1, 0.7}};
  const double n = std::sqrt(0.09 + 1.21 + 0.49);
  const auto   q = sphere_integrals(g);
  EXPECT_NEAR(q[0], M_PI * n, 1e-12);
  EXPECT_NEAR(q[1], M_PI / 2 * n * g[0], 1e-12);
  EXPECT_NEAR(q[2], M_PI / 12 * (n * n * n + 3 * n * g[0] * g[0]), 1e-12);
  EXPECT_NEAR(q[3], M_PI / 12 * 3 * n * g[0] * g[1], 1e-12);
}

TEST(KramersMoyal3D, NonCentralMomentsAgainstTheirRadialDensity)
{
  // |z + u e| for z a 3D standard normal has the density
  //   rho (e^{-(rho-u)^2/2} - e^{-(rho+u)^2/2}) / (u sqrt(2 pi)),
  // so E_n(u) is a 1D quadrature; series and closed form must both match it.
  for (const unsigned int n : {1u, 3u, 5u})
    for (const double u : {1e-3, 0.1, 1.0, 2.9, 3.0, 3.1, 5.0, 20.0})
    {
      const double want = integrate(
          [&](const double rho)
          {
            // e^{-(rho-u)^2/2} - e^{-(rho+u)^2/2}, without cancellation.
            return std::pow(rho, n) * rho * std::exp(-0.5 * (rho - u) * (rho - u)) *
                   -std::expm1(-2 * rho * u) / (u * std::sqrt(2 * M_PI));
          },
          0.0,
          u + 40.0);
      EXPECT_NEAR(internal::hard_sphere_moment_series(n, u) / want, 1.0, 1e-13)
          << "n = " << n << ", u = " << u;
      if (u >= 0.5)
      {
        EXPECT_NEAR(internal::hard_sphere_moment_closed_form(n, u) / want, 1.0, 1e-13)
            << "n = " << n << ", u = " << u;
      }
    }
}

TEST(KramersMoyal3D, MatchesQuadrature)
{
  // M enters only through k (D1 ~ k, D2 ~ k^2): two masses suffice.
  for (const double M : {0.5, 2.0})
    for (const double c_over_sigma : {0.0, 0.2, 1.0, 2.99, 3.01, 6.0})
    {
      const auto    p     = parameters(M, {{0.2, -0.1, 0.3}});
      const auto    gas   = gas_state(p);
      const double  sigma = std::sqrt(gas.T_g / p.gas_mass);
      const double  c     = c_over_sigma * sigma;
      const Moments want  = quadrature_moments(p, c);
      const auto    km    = KramersMoyalCoefficients<3>(p, gas);
      // V - u along a generic direction, to exercise the tensor's rotation.
      const Vec<3> e{{2.0 / 3, -1.0 / 3, 2.0 / 3}};
      const Vec<3> V{{0.2 + c * e[0], -0.1 + c * e[1], 0.3 + c * e[2]}};
      const auto   got       = km(V);
      double       drift_par = 0, D_par = 0, trace = 0;
      for (int i = 0; i < 3; ++i)
      {
        drift_par += got.D1[i] * e[i];
        trace += got.D2[i][i];
        for (int j = 0; j < 3; ++j)
          D_par += e[i] * got.D2[i][j] * e[j];
      }
      const double D_perp = 0.5 * (trace - D_par);
      const auto   where =
          "M = " + std::to_string(M) + ", c/sigma = " + std::to_string(c_over_sigma);
      EXPECT_NEAR(got.rate / want.rate, 1.0, 1e-11) << where;
      const double drift_scale = std::abs(want.rate) * (c + sigma);
      EXPECT_NEAR(drift_par, want.drift_parallel, 1e-11 * drift_scale) << where;
      EXPECT_NEAR(D_par / want.D_parallel, 1.0, 1e-11) << where;
      EXPECT_NEAR(D_perp / want.D_perpendicular, 1.0, 1e-11) << where;
      EXPECT_NEAR(km.diffusion_parallel(c) / want.D_parallel, 1.0, 1e-11) << where;
      EXPECT_NEAR(km.diffusion_perpendicular(c) / want.D_perpendicular, 1.0, 1e-11)
          << where;
      if (c > 0)
      {
        EXPECT_NEAR(km.drift_radial(c) / want.drift_parallel, 1.0, 1e-11) << where;
      }
      // D1 is along c_hat: no component across it.
      EXPECT_NEAR(
          got.D1[0] * e[1] - got.D1[1] * e[0], 0.0, 1e-14 * std::abs(want.rate * c));
    }
}

TEST(KramersMoyal3D, SmoothAcrossTheSeriesSwitch)
{
  // Series and closed form meet at u = 3 without a step: 1e-14 either side
  // of the switch the shapes may differ by their slope, ~3e-14, not more.
  const auto   p     = parameters(2.0);
  const auto   gas   = gas_state(p);
  const auto   km    = KramersMoyalCoefficients<3>(p, gas);
  const double sigma = std::sqrt(gas.T_g / p.gas_mass);
  const double below = internal::hard_sphere_series_switch * sigma * (1 - 1e-14);
  const double above = internal::hard_sphere_series_switch * sigma * (1 + 1e-14);
  EXPECT_NEAR(km.drift_radial(above) / km.drift_radial(below), 1.0, 1e-13);
  EXPECT_NEAR(km.diffusion_parallel(above) / km.diffusion_parallel(below), 1.0, 1e-13);
  EXPECT_NEAR(km.diffusion_perpendicular(above) / km.diffusion_perpendicular(below),
              1.0,
              1e-13);
  EXPECT_NEAR(
      km.diffusion_anisotropy(above) / km.diffusion_anisotropy(below), 1.0, 1e-13);
  EXPECT_NEAR(km.collision_rate({{above, 0, 0}}) / km.collision_rate({{below, 0, 0}}),
              1.0,
              1e-13);
}

TEST(KramersMoyal3D, DivergenceMatchesFiniteDifferences)
{
  const auto   p     = parameters(2.0, {{0.1, 0.0, -0.2}});
  const auto   gas   = gas_state(p);
  const auto   km    = KramersMoyalCoefficients<3>(p, gas);
  const double sigma = std::sqrt(gas.T_g / p.gas_mass);
  const double h     = 1e-4 * sigma;
  for (const Vec<3> &V : {Vec<3>{{0.3, 0.2, -0.1}}, Vec<3>{{2.0, -1.0, 0.5}}})
  {
    const auto m = km(V);
    for (int i = 0; i < 3; ++i)
    {
      double div = 0;
      for (int j = 0; j < 3; ++j)
      {
        Vec<3> plus = V, minus = V;
        plus[j] += h;
        minus[j] -= h;
        div += (km(plus).D2[i][j] - km(minus).D2[i][j]) / (2 * h);
      }
      EXPECT_NEAR(m.div_D2[i], div, 1e-7 * std::abs(m.rate * sigma));
    }
  }
}

TEST(KramersMoyal3D, LargeMassIsTheLangevinLimit)
{
  // At rest D2 = (M/(M+m))^2 (gamma_g T_g'/M^2) I and the drift's slope is
  // (M/(M+m)) gamma_g/M: the exact k = (1+alpha) m/(M+m) against the
  // Langevin (1+alpha) m/M, exactly, for any M.
  for (const double M : {2.0, 100.0, 1e4})
  {
    const auto   p   = parameters(M);
    const auto   gas = gas_state(p);
    const auto   km  = KramersMoyalCoefficients<3>(p, gas);
    const auto   t   = langevin_theory(p, gas, false, true);
    const double r   = M / (M + p.gas_mass);
    const auto   m0  = km({{0, 0, 0}});
    for (int i = 0; i < 3; ++i)
    {
      EXPECT_NEAR(
          m0.D2[i][i] / (r * r * t.gamma_g * t.T_g_prime / (M * M)), 1.0, 1e-13);
      EXPECT_EQ(m0.D1[i], 0.0);
    }
    EXPECT_EQ(m0.D2[0][1], 0.0);
    const double v = 1e-6 * std::sqrt(gas.T_g / p.gas_mass);
    EXPECT_NEAR(km.drift_radial(v) / v / (-r * t.gamma_g / M), 1.0, 1e-11);
    EXPECT_NEAR(m0.rate / t.omega0, 1.0, 1e-14);
  }
}

TEST(KramersMoyal3D, TailExponentOfTheTruncatedOperator)
{
  // Zero radial flux: c dlnP/dc = c (1 + 3k/2) D1_r / Dpar tends to -p with
  // p = 3/k + 9/2 (the bath drops out of the exponent).
  for (const double M : {1.0, 2.0, 25.0})
  {
    const auto   p     = parameters(M);
    const auto   gas   = gas_state(p);
    const auto   km    = KramersMoyalCoefficients<3>(p, gas);
    const double k     = km.jump_factor();
    const double sigma = std::sqrt(gas.T_g / p.gas_mass);
    const double c     = 1e4 * sigma;
    const double slope =
        c * (1 + 1.5 * k) * km.drift_radial(c) / km.diffusion_parallel(c);
    EXPECT_NEAR(-slope / kramers_moyal_tail_exponent(p), 1.0, 1e-6) << "M = " << M;
  }
}

TEST(KramersMoyal3D, RejectsOtherDimensions)
{
  auto p = parameters(2.0);
  EXPECT_THROW(KramersMoyalCoefficients<2>(p, gas_state(p)), std::invalid_argument);
  const auto gas = gas_state(p);
  p.dimension    = 2;
  EXPECT_THROW(KramersMoyalCoefficients<3>(p, gas), std::invalid_argument);
}
