// The stage planner (meshes/stage_planner.h) against exact facts: the
// Langevin prediction is the Ornstein-Uhlenbeck solution; a planned stage
// ends where the predicted width reaches the growth or narrowing limit or the
// mean its shift limit (to the bisection's resolution); the rest of a run
// that fits is one stage; the closure's prediction is the closure's ODE,
// tends to its root, and at alpha = 1 without the bath it is the exact
// temperature relaxation of an elastic gas at T_g.
#include <meshes/stage_planner.h>

#include <kernels/gas.h>
#include <kernels/gaussian_closure.h>
#include <kernels/langevin.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace granbath;
using namespace granbath::kernels;

namespace
{
  PhysicalParameters
  paper_physics(const double M)
  {
    PhysicalParameters p;
    p.intruder_mass = M;
    return p;
  }

  meshes::MomentPrediction
  prediction(const PhysicalParameters &p, const bool bath, const bool closure)
  {
    const GasState gas    = gas_state(p);
    const auto     theory = langevin_theory(p, gas, bath, true);
    return meshes::MomentPrediction(
        p, gas, bath, theory.T_tr, theory.relaxation_time(), closure);
  }
} // namespace

TEST(StagePlanner, LangevinPredictionIsTheOrnsteinUhlenbeckSolution)
{
  const auto               predict = prediction(paper_physics(100), true, false);
  const meshes::Moments<2> now{{3.0, -2.0, 9.0}}, ref{{0.5, 0.0, 1.0}};
  for (const double t : {0.0, 0.1, 1.0, 7.0})
  {
    const auto m = predict(now, ref, t);
    EXPECT_NEAR(m[0], 0.5 + 2.5 * std::exp(-t), 1e-15);
    EXPECT_NEAR(m[1], -2.0 * std::exp(-t), 1e-15);
    EXPECT_NEAR(m[2], 1.0 + 8.0 * std::exp(-2 * t), 1e-14);
  }
}

TEST(StagePlanner, StagesEndAtTheLimits)
{
  const auto                predict = prediction(paper_physics(100), true, false);
  const meshes::StageLimits limits;
  const meshes::Moments<2>  ref{{0, 0, 1}};
  // A hot start narrows: the stage ends where the width has shrunk by the
  // narrowing limit, sqrt(1 + 99 e^{-2t}) = 10 / 1.41.
  {
    const meshes::Moments<2> hot{{0, 0, 100}};
    const double             t = meshes::stage_length(hot, ref, 50, limits, predict);
    const double expected      = -0.5 * std::log((std::pow(10 / 1.41, 2) - 1) / 99);
    EXPECT_NEAR(t, expected, 1e-12);
  }
  // A cold start widens by the growth limit 2: sqrt(1 - 0.9999 e^{-2t}) = 0.02.
  {
    const meshes::Moments<2> cold{{0, 0, 1e-4}};
    const double             t = meshes::stage_length(cold, ref, 50, limits, predict);
    const double             expected = -0.5 * std::log((1 - 4e-4) / (1 - 1e-4));
    EXPECT_NEAR(t, expected, 1e-12);
  }
  // An offset start at the stationary width: the mean moves 4 widths,
  // 20 (1 - e^{-t}) = 4.
  {
    const meshes::Moments<2> offset{{20, 0, 1}};
    const double             t = meshes::stage_length(offset, ref, 50, limits, predict);
    EXPECT_NEAR(t, -std::log(0.8), 1e-12);
  }
  // Near the stationary state the rest of the run is one stage.
  {
    const meshes::Moments<2> near{{0.1, 0, 1.02}};
    EXPECT_EQ(meshes::stage_length(near, ref, 30, limits, predict), 30);
  }
}

TEST(StagePlanner, ClosurePredictionFollowsTheClosure)
{
  const PhysicalParameters p       = paper_physics(2);
  const GasState           gas     = gas_state(p);
  const auto               theory  = langevin_theory(p, gas, true, true);
  const auto               predict = prediction(p, true, true);
  const meshes::Moments<2> now{{0, 0, 4.0}}, ref{{0, 0, 1}};
  // Half a relaxation time of dT/dt = F(T), against an independent
  // integration (the explicit midpoint rule in 20000 steps, error ~1e-10).
  const auto rate = [&](const double v)
  {
    return gaussian_closure_rate_of_change(p, gas, true, true, v * theory.T_tr) *
           theory.relaxation_time() / theory.T_tr;
  };
  double             v = 4.0;
  const unsigned int n = 20000;
  const double       h = 0.5 / n;
  for (unsigned int k = 0; k < n; ++k)
    v += h * rate(v + 0.5 * h * rate(v));
  EXPECT_NEAR(predict(now, ref, 0.5)[2], v, 1e-8);
  // Long after, the closure's own stationary temperature.
  const double root = gaussian_closure(p, gas, true, true).T_tr / theory.T_tr;
  EXPECT_NEAR(predict(now, ref, 60)[2], root, 1e-12);
  EXPECT_GT(std::abs(root - 1.0),
            1e-3); // the closure differs from the Langevin limit at M = 2
}

TEST(StagePlanner, ClosureAtAlphaOneWithoutTheBathIsTheElasticRelaxation)
{
  // Elastic collisions only: the closure's stationary temperature is T_g
  // exactly, whatever M.
  PhysicalParameters p   = paper_physics(5);
  p.restitution          = 1.0;
  const GasState gas     = gas_state(p);
  const auto     theory  = langevin_theory(p, gas, false, true);
  const auto     predict = prediction(p, false, true);
  const double   T =
      predict(meshes::Moments<2>{{0, 0, 3.0}}, meshes::Moments<2>{{0, 0, 1}}, 200)[2] *
      theory.T_tr;
  EXPECT_NEAR(T / gas.T_g, 1.0, 1e-10);
}
