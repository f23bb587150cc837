// Physics tests of the FE solver with the Ornstein-Uhlenbeck effects (bath,
// Langevin gas). Every expected value below is an exact result of the
// Langevin theory (kernels/langevin.h), never a number the solver produced.
#include <solver/fokker_planck.h>
#include <solver/time_integrator.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace granbath;
using granbath::testing::make_scene;

namespace
{
  const std::string paper = R"(
subsection Physics
  set Intruder mass           = 100
  set Restitution coefficient = 0.8
  set Packing fraction        = 0.00785
end
subsection Output
  set Progress = false
end
)";

  /// Evolve to the given times (relaxation times); diagnostics at each.
  std::vector<Diagnostics>
  evolve(const FokkerPlanckProblem<2> &problem,
         const Scene                  &scene,
         const std::vector<double>    &times)
  {
    std::vector<Diagnostics> out;
    auto                     h = problem.initial_condition();
    integrate_linear_system(problem.mass_matrix(),
                            problem.discrete_operator(),
                            problem.time_settings(scene.time),
                            problem.dof_weights(),
                            0.0,
                            times,
                            h,
                            [&](double                        t,
                                const dealii::Vector<double> &y,
                                const TimeIntegrationStatistics &)
                            { out.push_back(problem.diagnostics(y, t)); });
    return out;
  }
} // namespace

// Paper scene M = 100: the stationary state of bath + Langevin gas is the
// Gaussian at T_tr = (gamma_b T_b + gamma_g T_g')/Gamma (Eq. Ttracer). With the
// Gaussian-ratio unknown h = 1 is the exact discrete stationary state, so the
// direct solve must give T_tr to far better than the required 1e-6.
TEST(Foundation, StationaryPaperSceneMatchesLangevinTheory)
{
  auto                   f = make_scene(paper + "set Task = stationary\n");
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
  const auto             theory = f.scene.reference_theory();
  EXPECT_NEAR(d.T_tr / theory.T_tr, 1.0, 1e-6);
  EXPECT_NEAR(d.T_tr / 0.460669, 1.0, 1e-6); // docs/physics.md's quoted paper value
  EXPECT_NEAR(d.mass, 1.0, 1e-12);
  EXPECT_NEAR(d.a2, 0.0, 1e-9);
  EXPECT_LT(d.L1_stationary, 1e-9);
  EXPECT_GE(d.min_P, 0.0);
}

// Same scene with the density unknown (no exactness built in): T_tr still to
// 1e-6, because Q_p (p >= 2) contains |v|^2 and the weak form then gives the
// second-moment balance exactly; the shape error is the discretisation error.
TEST(Foundation, StationaryDensityUnknownIsAccurate)
{
  auto                   f = make_scene(paper + R"(
set Task = stationary
subsection Discretization
  set Unknown = density
end
)");
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
  EXPECT_NEAR(d.T_tr / f.scene.reference_theory().T_tr, 1.0, 1e-6);
  EXPECT_LT(d.L2_stationary, 1e-4);
}

// Time evolution from a hot, offset Gaussian: after 12 relaxation times the
// temperature transient has decayed by e^{-24}; T_tr must match the theory to
// 1e-5, and the mean must follow its exact decay mu0 e^{-t}.
TEST(Foundation, EvolutionRelaxesToLangevinTemperature)
{
  auto                   f = make_scene(paper + R"(
subsection Initial condition
  set Temperature   = 1
  set Mean velocity = 0.05, -0.02
end
subsection Time stepping
  set End time = 12
  set Output interval = 0
end
)");
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             d = evolve(problem, f.scene, {1.0, 3.0, 12.0});
  EXPECT_NEAR(d.back().T_tr / f.scene.reference_theory().T_tr, 1.0, 1e-5);
  // The mean decays exactly as mu0 e^{-t} (t in relaxation times M/Gamma). The
  // check is made while the mean is still well above the discretisation error
  // of P (~1e-5 of the thermal speed), i.e. at t = 1 and 3, not at t = 12.
  for (const std::size_t k : {1, 2})
  {
    const double t = d[k].t / problem.units().time;
    EXPECT_NEAR(d[k].mean_velocity[0] / (0.05 * std::exp(-t)), 1.0, 1e-4)
        << "t = " << t;
    EXPECT_NEAR(d[k].mean_velocity[1] / (-0.02 * std::exp(-t)), 1.0, 1e-4)
        << "t = " << t;
  }
}

// Exact discrete mass conservation: zero-flux natural boundary condition (column
// sums of K vanish) plus the mass-preserving stage solves. 100 relaxation times.
TEST(Foundation, MassConservedOverHundredRelaxationTimes)
{
  auto                   f = make_scene(paper + R"(
subsection Initial condition
  set Temperature   = 0.3
  set Mean velocity = 0.05, 0
end
subsection Discretization
  set Element degree = 2
end
subsection Time stepping
  set Relative tolerance = 1e-6
end
)");
  FokkerPlanckProblem<2> problem(f.scene);
  std::vector<double>    times;
  for (int k = 1; k <= 20; ++k)
    times.push_back(5.0 * k);
  const auto   d  = evolve(problem, f.scene, times);
  const double m0 = d.front().mass;
  for (const auto &x : d)
    EXPECT_NEAR(x.mass / m0, 1.0, 1e-12) << "t = " << x.t;
  EXPECT_NEAR(d.back().T_tr / f.scene.reference_theory().T_tr, 1.0, 1e-6);
}

// Bath alone: an Ornstein-Uhlenbeck process at T_b; the run must report only
// the bath and relax to T_b (not to the combined Langevin T_tr).
TEST(Foundation, BathOnlyRelaxesToBathTemperature)
{
  auto                   f = make_scene(paper + R"(
subsection Effects
  set Gas model = none
end
subsection Time stepping
  set End time = 12
end
)");
  FokkerPlanckProblem<2> problem(f.scene);
  ASSERT_EQ(problem.effect_names(), std::vector<std::string>{"bath"});
  const auto d = evolve(problem, f.scene, {12.0});
  EXPECT_NEAR(d.back().T_tr, f.scene.physics.bath_temperature, 1e-5);
}

// Gas alone (Bath = false): relaxes to T_g' = (1+alpha) T_g/2 (Sec. 3.3), and
// no bath term is assembled (the answer would move towards T_b otherwise).
TEST(Foundation, GasOnlyRelaxesToEffectiveGasTemperature)
{
  auto                   f = make_scene(paper + R"(
subsection Effects
  set Bath = false
end
subsection Time stepping
  set End time = 12
end
)");
  FokkerPlanckProblem<2> problem(f.scene);
  ASSERT_EQ(problem.effect_names(), std::vector<std::string>{"langevin"});
  const auto   d       = evolve(problem, f.scene, {12.0});
  const auto   gas     = f.scene.gas_state();
  const double T_prime = 0.5 * (1 + f.scene.physics.restitution) * gas.T_g;
  EXPECT_NEAR(d.back().T_tr / T_prime, 1.0, 1e-5);
}

// Enskog off: chi is divided by g2 and T_g, gamma_g, T_tr follow; the FE answer
// must move to the g2 = 1 theory (which differs from the g2 > 1 one by ~1e-3).
TEST(Foundation, EnskogOffChangesChiAndTheAnswer)
{
  auto       on  = make_scene(paper + "set Task = stationary\n");
  auto       off = make_scene(paper + "set Task = stationary\nsubsection Effects\n set "
                                      "Enskog correction = false\nend\n");
  const auto gas_on = on.scene.gas_state(), gas_off = off.scene.gas_state();
  EXPECT_NEAR(gas_on.chi / gas_off.chi, kernels::enskog_g2(0.00785, 2), 1e-14);
  FokkerPlanckProblem<2> p_on(on.scene), p_off(off.scene);
  const double           T_on  = p_on.diagnostics(p_on.stationary_solution(), 0).T_tr;
  const double           T_off = p_off.diagnostics(p_off.stationary_solution(), 0).T_tr;
  EXPECT_NEAR(T_off / off.scene.reference_theory().T_tr, 1.0, 1e-8);
  EXPECT_GT(std::abs(T_on - T_off), 1e-4);
}

// Gas mean velocity u: the Langevin drift pulls towards u, so the stationary
// mean is gamma_g u / Gamma (and the temperature about that mean is T_tr).
TEST(Foundation, GasDriftShiftsStationaryMean)
{
  auto f = make_scene(paper + "set Task = stationary\nsubsection Physics\n set Gas "
                              "mean velocity = 0.05, -0.03\nend\n");
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
  const auto             t = f.scene.reference_theory();
  EXPECT_NEAR(d.mean_velocity[0], t.gamma_g * 0.05 / t.Gamma, 1e-10);
  EXPECT_NEAR(d.mean_velocity[1], t.gamma_g * -0.03 / t.Gamma, 1e-10);
  EXPECT_NEAR(d.T_tr / t.T_tr, 1.0, 1e-8);
}

// Explicit ERK on a coarse mesh reaches the same state as the implicit DIRK.
TEST(Foundation, ExplicitMethodAgreesWithImplicit)
{
  const std::string common = paper + R"(
subsection Initial condition
  set Temperature = 0.3
end
subsection Mesh
  set Cells per thermal speed = 0.75
end
subsection Discretization
  set Element degree = 2
end
)";
  auto              ex =
      make_scene(common + "subsection Time stepping\n set Method = explicit\nend\n");
  auto                   im = make_scene(common);
  FokkerPlanckProblem<2> p_ex(ex.scene), p_im(im.scene);
  const auto             d_ex = evolve(p_ex, ex.scene, {1.0});
  const auto             d_im = evolve(p_im, im.scene, {1.0});
  EXPECT_NEAR(d_ex.back().T_tr, d_im.back().T_tr, 1e-7);
  EXPECT_NEAR(d_ex.back().L2_exact, d_im.back().L2_exact, 1e-6);
}
