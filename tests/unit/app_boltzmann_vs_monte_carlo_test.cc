// The FE boltzmann operator (the master equation, deterministic) against the
// master-equation Monte Carlo (stochastic) in the paper's setting at M = 5,
// where both Kramers-Moyal truncations fail (docs/comparison.md: Langevin's
// T_tr is off by 19 standard errors, KM-2's by 134). Both solve the same
// equation by independent methods (the boltzmann effect never calls the Monte
// Carlo), so T_tr, a2, the initial decay rate -C'(0)/C(0) and D_tr must agree
// within the Monte Carlo's error bars (the FE's quadrature error, ~1e-6
// relative, is far below them): |FE - MC| < 3.5 standard errors, and the
// truncations' values must not (their distance is what the test would miss
// if the Monte Carlo were too noisy to tell).
#include <app/monte_carlo_scene.h>
#include <fe/correlation.h>
#include <fe/fokker_planck.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace granbath;

TEST(BoltzmannVsMonteCarlo, PaperSceneM5)
{
  auto f = granbath::testing::make_scene(R"(
set Task = monte-carlo
subsection Physics
  set Intruder mass = 5
end
subsection Effects
  set Gas model = boltzmann
end
subsection Monte Carlo
  set Walkers                      = 40000
  set Seed                         = 2024
  set Threads                      = 2
  set Measurement relaxation times = 250
end
subsection Output
  set Progress = false
end
)");
  const auto mc = run_scene_monte_carlo(f.scene, monte_carlo_settings(f.scene));
  ASSERT_EQ(mc.bound_violations, 0u);

  Scene fe_scene                         = f.scene;
  fe_scene.starts_from_initial_condition = false;
  FokkerPlanckProblem problem(fe_scene);
  const auto          h = problem.stationary_solution();
  const auto          d = problem.diagnostics(h, 0.0);
  const auto          c = fe_velocity_autocorrelation(problem, h, {}, fe_scene.time);

  const auto z = [](const double fe, const monte_carlo::Estimate &e)
  { return (fe - e.value) / e.error; };
  std::cout << "M = 5: T_tr FE " << d.T_tr << ", MC " << mc.T_tr.value << " +- "
            << mc.T_tr.error << " (z = " << z(d.T_tr, mc.T_tr) << ")\n"
            << "       a2 FE " << d.a2 << ", MC " << mc.a2.value << " +- " << mc.a2.error
            << " (z = " << z(d.a2, mc.a2) << ")\n"
            << "       decay rate FE " << c.initial_decay_rate << ", MC "
            << mc.initial_decay_rate.value << " +- " << mc.initial_decay_rate.error
            << " (z = " << z(c.initial_decay_rate, mc.initial_decay_rate) << ")\n"
            << "       D_tr FE " << c.D_tr << ", MC " << mc.D_tr.value << " +- "
            << mc.D_tr.error << " (z = " << z(c.D_tr, mc.D_tr) << ")\n";
  EXPECT_LT(std::abs(z(d.T_tr, mc.T_tr)), 3.5);
  EXPECT_LT(std::abs(z(d.a2, mc.a2)), 3.5);
  EXPECT_LT(std::abs(z(c.initial_decay_rate, mc.initial_decay_rate)), 3.5);
  EXPECT_LT(std::abs(z(c.D_tr, mc.D_tr)), 3.5);
  // The Langevin limit is measurably wrong here at this sample size.
  const auto theory = f.scene.reference_theory();
  EXPECT_GT(std::abs(z(theory.T_tr, mc.T_tr)), 5.0);
  EXPECT_GT(std::abs(z(theory.D_tr, mc.D_tr)), 5.0);
}
