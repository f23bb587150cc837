// Kernel tests for the gas state and the Langevin limit, against independent
// facts: the defining equation, exact limits and the paper's quoted numbers.
#include "kernels/gas.h"
#include "kernels/langevin.h"

#include <gtest/gtest.h>

#include <cmath>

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
