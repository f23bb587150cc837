// The FE boltzmann operator (the master equation, deterministic) against the
// master-equation Monte Carlo (stochastic) in the paper's setting at M = 5,
// where both Kramers-Moyal truncations fail (docs/comparison.md: Langevin's
// T_tr is off by 19 standard errors, KM-2's by 134). Both solve the same
// equation by independent methods (the boltzmann effect never calls the Monte
// Carlo), so T_tr, a2, the initial decay rate -C'(0)/C(0) and D_tr must agree
// within the Monte Carlo's error bars (the FE's quadrature error, ~1e-6
// relative, is far below them): |FE - MC| < 3.5 standard errors, and the
// truncations' values must not (their distance is what the test would miss
// if the Monte Carlo were too noisy to tell). The same at M = 0.5, an
// intruder lighter than the grains (BoltzmannVsMonteCarlo.*, 30 and 27 s),
// and for hard spheres (d = 3) at M = 2 (HardSpheresM2).
//
// The Monte Carlo against the Kramers-Moyal truncations at M = 100, in the
// paper's compare setting: its T_tr agrees with the FE stationary T_tr of
// every registered gas model (langevin, kramers-moyal) within 4 standard
// errors. At M = 100 the models differ from the exact master equation by ~1e-4
// relative in T_tr (docs/monte_carlo.md, "finite-mass shift"), a tenth of the
// error bar (MonteCarloVsFe.PaperSceneM100TemperatureAgrees, 31 s; the FE side
// of Task = compare is in app_monte_carlo_vs_fe_test.cc).
//
// Label slow: scripts/test.sh --all and CI run these.
#include <app/monte_carlo_scene.h>
#include <solver/correlation.h>
#include <solver/effect_registry.h>
#include <solver/fokker_planck.h>
#include <tests/support/unit_scenes.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

using namespace granbath;

namespace
{
  struct Agreement
  {
    monte_carlo::Result mc;
    double              fe_D_tr = 0;
  };

  /// Both solvers on the paper's scene at intruder mass M (\p mesh: extra
  /// Mesh entries; \p physics: extra Physics entries, in d = \p dim;
  /// \p extra: more scene text at the end), every
  /// |FE - MC| < 3.5 standard errors, and the Langevin limit's distance > 5
  /// (what the test would miss if the Monte Carlo were too noisy to tell).
  template <int dim = 2>
  Agreement
  check_agreement(const std::string &M,
                  const std::string &walkers,
                  const std::string &mesh,
                  const std::string &physics = "",
                  const std::string &extra   = "")
  {
    auto       f  = granbath::testing::make_scene(R"(
set Task = monte-carlo
subsection Physics
  set Intruder mass = )" + M + "\n" + physics +
                                           R"(
end
subsection Effects
  set Gas model = boltzmann
end
subsection Mesh
)" + mesh + R"(
end
subsection Monte Carlo
  set Walkers                      = )" + walkers +
                                           R"(
  set Seed                         = 2024
  set Threads                      = 2
  set Measurement relaxation times = 250
end
subsection Output
  set Progress = false
end
)" + extra);
    const auto mc = run_scene_monte_carlo(f.scene, monte_carlo_settings(f.scene));
    EXPECT_EQ(mc.bound_violations, 0u);

    Scene fe_scene                         = f.scene;
    fe_scene.starts_from_initial_condition = false;
    FokkerPlanckProblem<dim> problem(fe_scene);
    const auto               h = problem.stationary_solution();
    const auto               d = problem.diagnostics(h, 0.0);
    const auto c = fe_velocity_autocorrelation(problem, h, {}, fe_scene.time);

    const auto z = [](const double fe, const monte_carlo::Estimate &e)
    { return (fe - e.value) / e.error; };
    std::cout << "M = " << M << ": T_tr FE " << d.T_tr << ", MC " << mc.T_tr.value
              << " +- " << mc.T_tr.error << " (z = " << z(d.T_tr, mc.T_tr) << ")\n"
              << "       a2 FE " << d.a2 << ", MC " << mc.a2.value << " +- "
              << mc.a2.error << " (z = " << z(d.a2, mc.a2) << ")\n"
              << "       decay rate FE " << c.initial_decay_rate << ", MC "
              << mc.initial_decay_rate.value << " +- " << mc.initial_decay_rate.error
              << " (z = " << z(c.initial_decay_rate, mc.initial_decay_rate) << ")\n"
              << "       D_tr FE " << c.D_tr << ", MC " << mc.D_tr.value << " +- "
              << mc.D_tr.error << " (z = " << z(c.D_tr, mc.D_tr) << "), fitted tail "
              << mc.D_tr_tail << ", time unit " << mc.time_unit << " (M/Gamma "
              << mc.relaxation_time << ")\n";
    EXPECT_LT(std::abs(z(d.T_tr, mc.T_tr)), 3.5);
    EXPECT_LT(std::abs(z(d.a2, mc.a2)), 3.5);
    EXPECT_LT(std::abs(z(c.initial_decay_rate, mc.initial_decay_rate)), 3.5);
    EXPECT_LT(std::abs(z(c.D_tr, mc.D_tr)), 3.5);
    // The Langevin limit is measurably wrong here at this sample size.
    const auto theory = f.scene.reference_theory();
    EXPECT_GT(std::abs(z(theory.T_tr, mc.T_tr)), 5.0);
    EXPECT_GT(std::abs(z(theory.D_tr, mc.D_tr)), 5.0);
    return {mc, c.D_tr};
  }
} // namespace

TEST(BoltzmannVsMonteCarlo, PaperSceneM5)
{
  check_agreement("5", "40000", "");
}

// An intruder lighter than the grains: M = 0.5, where the gas's gamma_g/M
// (3.3) exceeds the collision rate r(u) = 0.87 and C(t) outlives M/Gamma =
// 0.30 (it decays at about 2 per time unit). The Monte Carlo counts its
// windows in its time unit 1/(gamma_b/M + r(u)) = 0.93 there
// (docs/monte_carlo.md, "The time unit"); with the windows in M/Gamma the
// cutoff at 1.5 time units left 4.5% of D_tr to the fitted tail and D_tr
// about 2 standard errors high at 1e5 walkers. The FE mesh of 0.5 cells per
// thermal speed is 1e-7 from the default one in T_tr and 4e-7 in a2, far
// below these error bars.
TEST(BoltzmannVsMonteCarlo, LightIntruderM05)
{
  const auto a =
      check_agreement("0.5", "100000", "  set Cells per thermal speed = 0.5");
  EXPECT_GT(a.mc.time_unit, 2 * a.mc.relaxation_time);
  // The cutoff covers C(t): the fitted tail is below 1e-3 of D_tr.
  EXPECT_LT(std::abs(a.mc.D_tr_tail), 1e-3 * a.fe_D_tr);
}

// Hard spheres (d = 3, parameters/include/hard_spheres_physics.prm) at M =
// 2, where the 3D Langevin T_tr is 40 error bars off: the 3D boltzmann
// operator (Q2, 7^3 cells; its error estimate in T_tr is 4.8e-5, below the
// Monte Carlo's 8e-5 at these walkers) against the 3D Monte Carlo.
TEST(BoltzmannVsMonteCarlo, HardSpheresM2)
{
  check_agreement<3>("2",
                     "50000",
                     "  set Cells per thermal speed  = 0.5\n"
                     "  set Number of thermal speeds = 6",
                     "  set Dimension               = 3\n"
                     "  set Gas particle radius     = 0.01\n"
                     "  set Intruder radius         = 0.01\n"
                     "  set Packing fraction        = 0.01\n",
                     "subsection Discretization\n"
                     "  set Element degree = 2\n"
                     "end\n");
}

TEST(MonteCarloVsFe, PaperSceneM100TemperatureAgrees)
{
  auto f = granbath::testing::make_scene(granbath::testing::paper_compare_scene(100));
  const auto settings = monte_carlo_settings(f.scene);
  const auto mc       = run_scene_monte_carlo(f.scene, settings);
  std::cout << "Monte Carlo: T_tr = " << mc.T_tr.value << " +- " << mc.T_tr.error
            << "\n";
  EXPECT_LT(mc.T_tr.error / mc.T_tr.value, 1.5e-3); // precise enough to mean something
  EXPECT_EQ(mc.bound_violations, 0u);

  unsigned int n_models = 0;
  for (const auto &name : physics_gas_models())
  {
    Scene scene     = f.scene;
    scene.gas_model = name;
    FokkerPlanckProblem<2> problem(scene);
    const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
    const double           z = (mc.T_tr.value - d.T_tr) / mc.T_tr.error;
    std::cout << "FE " << name << ": T_tr = " << d.T_tr << ", z = " << z << "\n";
    EXPECT_LT(std::abs(z), 4.0) << name;
    ++n_models;
  }
  EXPECT_GE(n_models, 1u);
}
