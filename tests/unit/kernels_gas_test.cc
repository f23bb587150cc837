// Kernel tests for the gas state and the Langevin limit, against independent
// facts: the defining equation, exact limits and the paper's quoted numbers.
#include "kernels/gas.h"
#include "kernels/langevin.h"

#include <gtest/gtest.h>

#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

using namespace granbath::kernels;

namespace
{
  PhysicalParameters
  paper_parameters()
  {
    return PhysicalParameters{}; // defaults are the paper's Fig. 1 setting (M = 100)
  }
} // namespace

TEST(GasState, PaperNumbers)
{
  // docs/physics.md: n = 24.98733, g2 = 1.012398, chi = 0.5059423, T_g = 0.4737136.
  const auto s = gas_state(paper_parameters());
  EXPECT_NEAR(s.n, 24.98733, 5e-5);
  EXPECT_NEAR(s.g2, 1.012398, 5e-7);
  EXPECT_NEAR(s.chi, 0.5059423, 5e-8);
  EXPECT_NEAR(s.T_g, 0.4737136, 5e-8);
}

TEST(GasState, TemperatureSatisfiesItsEquation)
{
  for (const double alpha : {0.0, 0.3, 0.8, 0.99})
    for (const double phi : {0.001, 0.00785, 0.07, 0.3})
      for (const double gamma_b : {0.01, 0.1, 10.0})
      {
        auto p             = paper_parameters();
        p.restitution      = alpha;
        p.packing_fraction = phi;
        p.bath_drag        = gamma_b;
        const auto   s     = gas_state(p);
        const double rhs = p.bath_temperature - s.chi_g * std::sqrt(M_PI * p.gas_mass) *
                                                    (1 - alpha * alpha) /
                                                    (2 * gamma_b) *
                                                    std::pow(s.T_g, 1.5);
        EXPECT_NEAR(s.T_g, rhs, 1e-13 * p.bath_temperature)
            << "alpha=" << alpha << " phi=" << phi << " gamma_b=" << gamma_b;
        EXPECT_GT(s.T_g, 0.0);
      }
}

TEST(GasState, ElasticGasIsAtBathTemperature)
{
  auto p        = paper_parameters();
  p.restitution = 1.0;
  const auto s  = gas_state(p);
  EXPECT_EQ(s.T_g, p.bath_temperature);
  const auto t = langevin_theory(p, s, true, true);
  EXPECT_NEAR(t.T_tr, p.bath_temperature, 1e-15);
  EXPECT_NEAR(t.T_g_prime, p.bath_temperature, 1e-15);
}

TEST(GasState, StrongBathPinsGasToBathTemperature)
{
  auto   p            = paper_parameters();
  double previous_gap = 1.0;
  for (const double gamma_b : {1.0, 1e2, 1e4, 1e6})
  {
    p.bath_drag      = gamma_b;
    const double gap = p.bath_temperature - gas_state(p).T_g;
    EXPECT_GT(gap, 0.0);
    EXPECT_LT(gap, previous_gap);
    previous_gap = gap;
  }
  EXPECT_LT(previous_gap, 1e-5);
}

TEST(GasState, EnskogOffSetsG2ToOne)
{
  auto       p        = paper_parameters();
  const auto on       = gas_state(p);
  p.enskog_correction = false;
  const auto off      = gas_state(p);
  EXPECT_EQ(off.g2, 1.0);
  // chi scales with g2 alone; n and l0 do not change.
  EXPECT_NEAR(on.chi / off.chi, on.g2, 1e-15);
  EXPECT_EQ(on.l0, off.l0);
  // The gas cools less without the Enskog enhancement of gas-gas collisions.
  EXPECT_GT(off.T_g, on.T_g);
}

TEST(Langevin, PaperNumbers)
{
  // docs/physics.md: omega0 = 0.872869, gamma_g = 1.571163, T_tr = 0.460669, D_tr =
  // 0.275658.
  const auto p = paper_parameters();
  const auto t = langevin_theory(p, gas_state(p), true, true);
  EXPECT_NEAR(t.omega0, 0.872869, 5e-7);
  EXPECT_NEAR(t.gamma_g, 1.571163, 5e-7);
  EXPECT_NEAR(t.T_tr, 0.460669, 5e-7);
  EXPECT_NEAR(t.D_tr, 0.275658, 5e-7);
}

TEST(Langevin, EnergyFluxesBalance)
{
  // Q_b = 2 gamma_b/M (T_b - T_tr) and Q_g = 2 gamma_g/M (T_g' - T_tr) cancel.
  const auto   p  = paper_parameters();
  const auto   t  = langevin_theory(p, gas_state(p), true, true);
  const double Qb = 2 * t.gamma_b / p.intruder_mass * (p.bath_temperature - t.T_tr);
  const double Qg = 2 * t.gamma_g / p.intruder_mass * (t.T_g_prime - t.T_tr);
  EXPECT_NEAR(Qb + Qg, 0.0, 1e-15);
  EXPECT_GT(Qb, 0.0); // energy flows from the bath through the intruder into the gas
}

TEST(Langevin, SingleSources)
{
  const auto p = paper_parameters();
  const auto s = gas_state(p);
  EXPECT_DOUBLE_EQ(langevin_theory(p, s, true, false).T_tr, p.bath_temperature);
  const auto gas_only = langevin_theory(p, s, false, true);
  EXPECT_DOUBLE_EQ(gas_only.T_tr, 0.5 * (1 + p.restitution) * s.T_g);
  EXPECT_THROW(langevin_theory(p, s, false, false), std::invalid_argument);
}

TEST(Langevin, AutocorrelationIntegratesToDiffusion)
{
  // D_tr = int_0^inf C(t) dt, by the trapezoidal rule on a fine grid.
  const auto   p        = paper_parameters();
  const auto   t        = langevin_theory(p, gas_state(p), true, true);
  const double dt       = t.relaxation_time() * 1e-3;
  double       integral = 0.5 * langevin_autocorrelation(t, 0.0) * dt;
  for (int i = 1; i < 40000; ++i)
    integral += langevin_autocorrelation(t, i * dt) * dt;
  // Trapezoid error is relative (dt Gamma/M)^2/12 ~ 1e-7.
  EXPECT_NEAR(integral / t.D_tr, 1.0, 1e-6);
}

// ---------------------------------------------------------------------------
// Both dimensions (docs/physics.md, "Three dimensions"): each constant against
// an independent computation, by quadrature over the gas's Maxwellian and the
// sphere of collision directions or from the equation of state it comes from.

namespace
{
  using boost::math::quadrature::gauss_kronrod;

  PhysicalParameters
  in_dimension(const unsigned int d)
  {
    PhysicalParameters p;
    p.dimension = d;
    return p;
  }

  /// \f$ \int ds\, f(s\cdot e) \f$ over the unit circle or sphere, by
  /// quadrature in the angle to a fixed axis e.
  template <class F>
  double
  over_directions(const unsigned int d, const F &f)
  {
    if (d == 2)
      return gauss_kronrod<double, 61>::integrate(
          [&](const double t) { return f(std::cos(t)); }, -M_PI, M_PI, 10, 1e-14);
    return 2 * M_PI *
           gauss_kronrod<double, 61>::integrate(
               [&](const double t) { return f(std::cos(t)) * std::sin(t); },
               0.0,
               M_PI,
               10,
               1e-14);
  }

  /// \f$ E|w|^n \f$ for w a d-dimensional Gaussian of variance sigma^2 per
  /// component, by radial quadrature normalised by its own n = 0 integral.
  double
  gaussian_moment_of_norm(const unsigned int d, const double sigma, const double n)
  {
    const auto radial = [&](const double power)
    {
      return gauss_kronrod<double, 61>::integrate(
          [&](const double r) {
            return std::pow(r, d - 1 + power) * std::exp(-r * r / (2 * sigma * sigma));
          },
          0.0,
          std::numeric_limits<double>::infinity(),
          15,
          1e-14);
    };
    return radial(n) / radial(0);
  }
} // namespace

TEST(GasStateAnyDimension, DensityAndPairCorrelationFromTheEquationOfState)
{
  // n times a grain's area or volume is phi; g2 is (Z - 1)/(2^{d-1} phi) with
  // Z the compressibility factor of the equation of state g2 belongs to:
  // Henderson's (1 + phi^2/8)/(1 - phi)^2 for disks, Carnahan-Starling's
  // (1 + phi + phi^2 - phi^3)/(1 - phi)^3 for spheres.
  for (const double phi : {1e-4, 0.00785, 0.1, 0.3, 0.5, 0.6})
  {
    const double r = 0.01;
    EXPECT_NEAR(number_density(phi, r, 2) * M_PI * r * r / phi, 1.0, 1e-15);
    EXPECT_NEAR(
        number_density(phi, r, 3) * 4.0 / 3.0 * M_PI * r * r * r / phi, 1.0, 1e-15);
    const double Z2 = (1 + phi * phi / 8) / ((1 - phi) * (1 - phi));
    const double Z3 = (1 + phi + phi * phi - phi * phi * phi) / std::pow(1 - phi, 3);
    EXPECT_NEAR(enskog_g2(phi, 2), (Z2 - 1) / (2 * phi), 1e-12) << phi;
    EXPECT_NEAR(enskog_g2(phi, 3), (Z3 - 1) / (4 * phi), 1e-12) << phi;
  }
  // chi = g2 n (r+R)^{d-1} and chi_g = g2 n (2r)^{d-1}, here with R = 3r.
  for (const unsigned int d : {2u, 3u})
  {
    auto p            = in_dimension(d);
    p.intruder_radius = 3 * p.gas_radius;
    const auto s      = gas_state(p);
    EXPECT_NEAR(s.chi / (s.g2 * s.n * std::pow(4 * p.gas_radius, d - 1)), 1.0, 1e-15);
    EXPECT_NEAR(s.chi_g / (s.g2 * s.n * std::pow(2 * p.gas_radius, d - 1)), 1.0, 1e-15);
  }
}

TEST(GasStateAnyDimension, PairCorrelationStopsAtThePackingLimit)
{
  // Random close packing bounds the hard-sphere g2, hexagonal close packing
  // the hard-disk one; past them the gas state is an error, not a number.
  EXPECT_NEAR(packing_limit(2), 0.9069, 1e-4);
  EXPECT_EQ(packing_limit(3), 0.64);
  EXPECT_NO_THROW(enskog_g2(0.639, 3));
  EXPECT_THROW(enskog_g2(0.64, 3), std::domain_error);
  EXPECT_THROW(enskog_g2(0.7, 3), std::domain_error);
  EXPECT_NO_THROW(enskog_g2(0.7, 2));
  EXPECT_THROW(enskog_g2(0.91, 2), std::domain_error);
  auto p             = in_dimension(3);
  p.packing_fraction = 0.65;
  EXPECT_THROW(gas_state(p), std::domain_error);
  p.dimension = 4;
  EXPECT_THROW(gas_state(p), std::domain_error);
}

TEST(GasStateAnyDimension, TemperatureBalancesCollisionalCooling)
{
  // Per grain the bath heats at 2 (gamma_b/m)(T_b - T) and a collision of
  // normal relative speed a = g.s removes (1 - alpha^2) m a^2/4 from the pair,
  // at the rate chi_g (g.s)_+ per grain: stationarity is
  //   2 (gamma_b/m)(T_b - T) = (chi_g/d)(1 - alpha^2)(m/4) E_g int ds (g.s)_+^3
  // with g Gaussian of variance 2T/m per component. The right side is
  // computed here by quadrature over the directions and the norm of g.
  for (const unsigned int d : {2u, 3u})
    for (const double alpha : {0.0, 0.5, 0.8, 0.99})
      for (const double phi : {0.001, 0.01, 0.3})
      {
        auto p             = in_dimension(d);
        p.restitution      = alpha;
        p.packing_fraction = phi;
        const auto   s     = gas_state(p);
        const double m     = p.gas_mass;
        const double cube_over_directions =
            over_directions(d, [](const double c) { return c > 0 ? c * c * c : 0.0; });
        const double E_g3 = gaussian_moment_of_norm(d, std::sqrt(2 * s.T_g / m), 3);
        const double cooling =
            s.chi_g / d * (1 - alpha * alpha) * m / 4 * cube_over_directions * E_g3;
        const double heating = 2 * p.bath_drag / m * (p.bath_temperature - s.T_g);
        EXPECT_NEAR(cooling / heating, 1.0, 1e-11)
            << "d = " << d << ", alpha = " << alpha << ", phi = " << phi;
      }
}

TEST(LangevinAnyDimension, RateAtRestAndDragFromQuadrature)
{
  // omega0 = chi E_w int ds (w.s)_+, the collision rate of an intruder at rest;
  // the drag follows from the drift of a slow intruder, D1 = -k chi E_w int ds
  // (g.s)_+^2 s with g = V - w. To first order in V, int ds (g.s)_+^2 s =
  // |g| g times the constant C = int ds (s.e)_+^2 (s.e), and
  // E[|w - V| (V - w)] = (1 + 1/d) E|w| V, so gamma_g / M = k chi C (1 + 1/d)
  // E|w| with the large-mass k = (1 + alpha) m/M.
  for (const unsigned int d : {2u, 3u})
    for (const double alpha : {0.3, 0.8, 1.0})
    {
      auto p              = in_dimension(d);
      p.restitution       = alpha;
      const auto   s      = gas_state(p);
      const auto   t      = langevin_theory(p, s, true, true);
      const double sigma  = std::sqrt(s.T_g / p.gas_mass);
      const double mean_w = gaussian_moment_of_norm(d, sigma, 1);
      const double rate_at_rest =
          s.chi * mean_w *
          over_directions(d, [](const double c) { return std::max(c, 0.0); });
      const double C =
          over_directions(d, [](const double c) { return c > 0 ? c * c * c : 0.0; });
      const double drag = (1 + alpha) * p.gas_mass * s.chi * C * (1 + 1.0 / d) * mean_w;
      EXPECT_NEAR(t.omega0 / rate_at_rest, 1.0, 1e-12) << "d = " << d;
      EXPECT_NEAR(t.gamma_g / drag, 1.0, 1e-12) << "d = " << d << ", alpha = " << alpha;
      // The per-component OU structure holds in any d.
      EXPECT_NEAR(t.T_tr,
                  (t.gamma_b * p.bath_temperature + t.gamma_g * t.T_g_prime) / t.Gamma,
                  1e-15);
      EXPECT_EQ(t.mean_velocity.size(), d);
    }
}

TEST(LangevinAnyDimension, TwoDimensionsKeepThePaperAndThreeDiffer)
{
  // The same grains and packing fraction in 3D: a different gas, so the
  // stationary temperatures must differ (a 3D run falling back to 2D formulas
  // is caught here and by the quadratures above).
  const auto p2 = in_dimension(2), p3 = in_dimension(3);
  const auto t2 = langevin_theory(p2, gas_state(p2), true, true);
  const auto t3 = langevin_theory(p3, gas_state(p3), true, true);
  EXPECT_NEAR(t2.T_tr, 0.460669, 5e-7);
  EXPECT_GT(std::abs(t3.T_tr - t2.T_tr), 1e-3);
}
