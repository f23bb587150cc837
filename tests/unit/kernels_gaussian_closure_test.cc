// The Gaussian closure of the intruder's temperature (kernels/gaussian_closure.h,
// docs/theory.md "Gaussian closure") against independent facts: the exact
// energy balance of the master equation averaged over a Maxwellian with the
// verified jump moments D1, D2 (docs/physics.md) and, in d = 2 and 3, by
// quadrature over the collision axis; the exact stationary states without the
// bath and at alpha = 1, and the Langevin limit at large M.
#include "kernels/gas.h"
#include "kernels/gaussian_closure.h"
#include "kernels/kramers_moyal.h"
#include "kernels/langevin.h"

#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace granbath::kernels;

namespace
{
  /// dT/dt from the collisions for P Maxwellian at T: T = M <|V|^2>/2 in 2D
  /// and d<|V|^2>/dt = 2 <V.D1> + 2 <tr D2> (exact for the master equation),
  /// averaged over |V| = c with the weight (M/T) c exp(-M c^2/(2T)).
  double
  collisional_rate_by_quadrature(const PhysicalParameters &p,
                                 const GasState           &gas,
                                 const double              T)
  {
    const KramersMoyalCoefficients<2> km(p, gas);
    const double                      M = p.intruder_mass;
    const auto                        f = [&](const double c)
    {
      const auto j = km(Vec2{{c, 0.0}});
      return (2 * c * j.D1[0] + 2 * (j.D2[0][0] + j.D2[1][1])) * (M / T) * c *
             std::exp(-M * c * c / (2 * T));
    };
    return 0.5 * M *
           boost::math::quadrature::gauss_kronrod<double, 61>::integrate(
               f, 0.0, std::numeric_limits<double>::infinity(), 15, 1e-14);
  }
} // namespace

TEST(GaussianClosure, CollisionTermIsTheEnergyBalanceOverAMaxwellian)
{
  // The closed form against the quadrature of the verified moments, at
  // temperatures on both sides of the stationary one and masses from below
  // the gas grain's to far above it.
  for (const double M : {0.5, 2.0, 25.0, 1000.0})
    for (const double alpha : {0.3, 0.8, 1.0})
      for (const double T : {0.05, 0.47, 3.0})
      {
        PhysicalParameters p;
        p.intruder_mass   = M;
        p.restitution     = alpha;
        const auto   gas  = gas_state(p);
        const double want = collisional_rate_by_quadrature(p, gas, T);
        const double got  = gaussian_closure_rate_of_change(p, gas, false, true, T);
        EXPECT_NEAR(got, want, 1e-11 * std::abs(want))
            << "M = " << M << ", alpha = " << alpha << ", T = " << T;
      }
}

TEST(GaussianClosure, CollisionTermIsTheEnergyBalanceOverAMaxwellianIn3D)
{
  // The same with the hard-sphere moments: T = M<|V|^2>/3, the radial weight
  // of a 3D Maxwellian c^2 exp(-M c^2/(2T)) normalised by quadrature.
  using boost::math::quadrature::gauss_kronrod;
  const double inf = std::numeric_limits<double>::infinity();
  for (const double M : {0.5, 2.0, 25.0, 1000.0})
    for (const double alpha : {0.3, 0.8, 1.0})
      for (const double T : {0.05, 0.47, 3.0})
      {
        PhysicalParameters p;
        p.dimension                           = 3;
        p.intruder_mass                       = M;
        p.restitution                         = alpha;
        const auto                        gas = gas_state(p);
        const KramersMoyalCoefficients<3> km(p, gas);
        const auto                        weight = [&](const double c)
        { return c * c * std::exp(-M * c * c / (2 * T)); };
        const auto f = [&](const double c) {
          return energy_rate<3>({{c, 0.0, 0.0}}, km({{c, 0.0, 0.0}})) * weight(c);
        };
        const double want =
            M / 3 * gauss_kronrod<double, 61>::integrate(f, 0.0, inf, 15, 1e-14) /
            gauss_kronrod<double, 61>::integrate(weight, 0.0, inf, 15, 1e-14);
        const double got = gaussian_closure_rate_of_change(p, gas, false, true, T);
        EXPECT_NEAR(got, want, 1e-11 * std::abs(want))
            << "M = " << M << ", alpha = " << alpha << ", T = " << T;
      }
}

TEST(GaussianClosure, CollisionTermByQuadratureOverTheCollisionAxis)
{
  // Any d, independently of the jump moments: a collision along s changes
  // |V|^2 by k^2 a^2 - 2 k a (V.s), a = (V - w).s > 0, at rate chi a, and only
  // the components along s matter, so with V and w Maxwellian
  //   dT/dt = (M/d) chi |S^{d-1}| E[a_+ (k^2 a^2 - 2 k a V_s)]
  // over two independent 1D Gaussians V_s ~ N(0, T/M), w_s ~ N(0, T_g/m);
  // |S^1| = 2 pi, |S^2| = 4 pi.
  using boost::math::quadrature::gauss_kronrod;
  const double inf = std::numeric_limits<double>::infinity();
  for (const unsigned int d : {2u, 3u})
    for (const double M : {0.5, 2.0, 25.0})
      for (const double alpha : {0.3, 0.8})
        for (const double T : {0.05, 0.47, 3.0})
        {
          PhysicalParameters p;
          p.dimension           = d;
          p.intruder_mass       = M;
          p.restitution         = alpha;
          const auto   gas      = gas_state(p);
          const double k        = jump_factor(p);
          const double sV       = std::sqrt(T / M);
          const double sw       = std::sqrt(gas.T_g / p.gas_mass);
          const auto   gaussian = [](const double x, const double s)
          { return std::exp(-x * x / (2 * s * s)) / (std::sqrt(2 * M_PI) * s); };
          const auto inner = [&](const double V)
          {
            // a > 0 means w < V.
            const auto f = [&](const double w)
            {
              const double a = V - w;
              return a * (k * k * a * a - 2 * k * a * V) * gaussian(w, sw);
            };
            return gauss_kronrod<double, 61>::integrate(f, -inf, V, 15, 1e-13) *
                   gaussian(V, sV);
          };
          const double E =
              gauss_kronrod<double, 61>::integrate(inner, -inf, inf, 15, 1e-13);
          const double sphere = d == 2 ? 2 * M_PI : 4 * M_PI;
          const double want   = M / d * gas.chi * sphere * E;
          const double got    = gaussian_closure_rate_of_change(p, gas, false, true, T);
          EXPECT_NEAR(got, want, 1e-10 * std::abs(want))
              << "d = " << d << ", M = " << M << ", alpha = " << alpha << ", T = " << T;
        }
}

TEST(GaussianClosure, ExactStationaryStates)
{
  for (const unsigned int d : {2u, 3u})
    for (const double M : {0.5, 2.0, 100.0})
      for (const double alpha : {0.0, 0.5, 0.8})
      {
        PhysicalParameters p;
        p.dimension     = d;
        p.intruder_mass = M;
        p.restitution   = alpha;
        const auto gas  = gas_state(p);
        // Without the bath the stationary state is Maxwellian (the effective-
        // mass argument): the closure is exact there.
        const double T_star = (1 + alpha) * M * gas.T_g / (2 * M + (1 - alpha) * 1.0);
        EXPECT_NEAR(gaussian_closure(p, gas, false, true).T_tr, T_star, 1e-14 * T_star);
        // Bath alone: T_b, relaxing at 2 gamma_b/M.
        const auto bath = gaussian_closure(p, gas, true, false);
        EXPECT_NEAR(bath.T_tr, p.bath_temperature, 1e-14);
        EXPECT_NEAR(bath.temperature_rate, 2 * p.bath_drag / M, 1e-15 / M);
      }
  // alpha = 1: the gas is at T_b and so is the intruder.
  for (const unsigned int d : {2u, 3u})
  {
    PhysicalParameters p;
    p.dimension     = d;
    p.intruder_mass = 2;
    p.restitution   = 1;
    const auto gas  = gas_state(p);
    EXPECT_NEAR(gaussian_closure(p, gas, true, true).T_tr, p.bath_temperature, 1e-14);
  }
}

// With one source alone the root is where the bracket ends, and F there is
// 0 up to round-off of either sign: the closure must return it, not fail to
// bracket it (the long sweep's no-bath draw fuzz_valid_665, M = 2.20364,
// alpha = 0.05, phi = 0.48114, T_b = 72.1277, stopped with boost's "do not
// bracket the root"; docs/stability.md).
TEST(GaussianClosure, OneSourceAloneOverTheParameterRange)
{
  unsigned int n = 0;
  for (const double M : {0.1, 0.5, 1.0, 2.20364, 7.0, 100.0, 1e4, 1e8})
    for (const double alpha : {0.0, 0.05, 0.5, 0.8, 1.0})
      for (const double phi : {1e-6, 0.00785, 0.3, 0.48114, 0.7})
        for (const double T_b : {1e-3, 1.0, 72.1277, 1e3})
        {
          PhysicalParameters p;
          p.intruder_mass    = M;
          p.restitution      = alpha;
          p.packing_fraction = phi;
          p.bath_temperature = T_b;
          p.bath_drag        = 0.00179883;
          const auto   gas   = gas_state(p);
          const double T_star =
              (1 + alpha) * M * gas.T_g / (2 * M + (1 - alpha) * p.gas_mass);
          EXPECT_NEAR(
              gaussian_closure(p, gas, false, true).T_tr, T_star, 1e-13 * T_star)
              << "no bath: M = " << M << ", alpha = " << alpha << ", phi = " << phi
              << ", T_b = " << T_b;
          EXPECT_NEAR(gaussian_closure(p, gas, true, false).T_tr, T_b, 1e-13 * T_b);
          ++n;
        }
  EXPECT_EQ(n, 800u);
}

TEST(GaussianClosure, LangevinLimitAtLargeMass)
{
  // T_tr and the rate tend to the Langevin T_tr and 2 Gamma/M, with
  // differences of O(m/M): ten times the mass, a tenth of the difference.
  for (const unsigned int d : {2u, 3u})
  {
    double previous_T = 0, previous_rate = 0;
    for (const double M : {1e2, 1e3, 1e4, 1e5})
    {
      PhysicalParameters p;
      p.dimension        = d;
      p.intruder_mass    = M;
      const auto   gas   = gas_state(p);
      const auto   c     = gaussian_closure(p, gas, true, true);
      const auto   l     = langevin_theory(p, gas, true, true);
      const double dT    = std::abs(c.T_tr / l.T_tr - 1);
      const double drate = std::abs(c.temperature_rate * l.relaxation_time() / 2 - 1);
      std::cout << "d = " << d << ", M = " << M << ": T_tr/T_Langevin - 1 = " << dT
                << ", rate/(2 Gamma/M) - 1 = " << drate << "\n";
      EXPECT_LT(drate, 3.0 / M);
      if (previous_T > 0)
      {
        EXPECT_NEAR(previous_T / dT, 10, 0.5);
        EXPECT_NEAR(previous_rate / drate, 10, 0.5);
      }
      previous_T    = dT;
      previous_rate = drate;
    }
  }
}
