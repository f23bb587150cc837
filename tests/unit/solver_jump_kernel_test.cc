// The nonlocal operator path, through an effect that is only a jump kernel
// (solver/effects/relaxation_test.h): BGK-like relaxation at the rate nu to a
// fixed Gaussian G_0 (temperature T_0, mean u_0), no bath, no flux,
//   dP/dt = nu G_0 int P - nu P,   P(t) = G_0 + (P(0) - G_0) e^{-nu t}.
// Exact answers, all in closed form:
//  - stationary state G_0: T_tr = T_0, a2 = 0, <V> = u_0;
//  - evolution from a Gaussian P(0) of temperature T_i, mean 0: the mixture
//    above, whose mean is u_0 (1 - e) and whose <|V|^2> is
//    (1 - e)(2 T_0/M + |u_0|^2) + e 2 T_i/M, e = e^{-nu t};
//  - about G_0 the connected autocorrelation C(t) = (T_0/M) e^{-nu t}: decay
//    rate nu, D_tr = T_0/(M nu);
//  - the relaxation spectrum: 0 (G_0) and -nu, in scaled units -nu M/Gamma.
// The effect is one file plus one registry line; none of the solvers used
// here (stationary, ARKODE, Krylov correlation, ARPACK) knows of it.
#include <solver/correlation.h>
#include <solver/fokker_planck.h>
#include <solver/spectrum.h>
#include <solver/time_integrator.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace granbath;

namespace
{
  constexpr double M = 100, nu = 0.03, T0 = 0.5, u0x = 0.03, Ti = 2.0;

  granbath::testing::SceneFixture
  relaxation_scene(const std::string &task)
  {
    return granbath::testing::make_scene(R"(
set Task = )" + task + R"(
subsection Physics
  set Intruder mass = 100
end
subsection Effects
  set Bath = false
  set Gas model = relaxation-test
  subsection Relaxation test
    set Rate = 0.03
    set Temperature = 0.5
    set Mean velocity = 0.03, 0
  end
end
subsection Initial condition
  set Temperature = 2
end
)");
  }
} // namespace

TEST(JumpKernel, SolversChooseFromProperties)
{
  const auto             f = relaxation_scene("stationary");
  FokkerPlanckProblem<2> problem(f.scene);
  EXPECT_FALSE(problem.discrete_operator().is_sparse());
  EXPECT_EQ(problem.discrete_operator().low_rank().rank(), 1u);
  EXPECT_EQ(problem.unknown_kind(), Unknown::density);
  EXPECT_EQ(problem.time_settings(f.scene.time).preconditioner,
            TimeSteppingSettings::Preconditioner::direct);
  EXPECT_FALSE(problem.has_exact_transient());
}

TEST(JumpKernel, DiscreteOperatorConservesMass)
{
  // 1^T K = 0: the column sums of gain and loss cancel for any P.
  const auto             f = relaxation_scene("stationary");
  FokkerPlanckProblem<2> problem(f.scene);
  const auto            &K = problem.discrete_operator();
  dealii::Vector<double> ones(K.m()), sums(K.m()), gain_sums(K.m());
  ones = 1.0;
  K.Tvmult(sums, ones);
  // The scale: the loss part alone.
  for (unsigned int k = 0; k < K.low_rank().rank(); ++k)
    gain_sums.add(K.low_rank().U[k] * ones, K.low_rank().V[k]);
  EXPECT_LT(sums.linfty_norm(), 1e-13 * gain_sums.linfty_norm());
}

TEST(JumpKernel, StationaryStateIsTheTargetGaussian)
{
  const auto             f = relaxation_scene("stationary");
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             h = problem.stationary_solution();
  const auto             d = problem.diagnostics(h, 0.0);
  std::cout << "stationary: T_tr = " << d.T_tr << ", a2 = " << d.a2 << ", <V> = ("
            << d.mean_velocity[0] << ", " << d.mean_velocity[1]
            << "), min P = " << d.min_P << ", " << problem.n_dofs() << " dofs\n";
  EXPECT_NEAR(d.mass, 1.0, 1e-12);
  EXPECT_NEAR(d.T_tr / T0, 1.0, 1e-7);
  EXPECT_NEAR(d.a2, 0.0, 1e-7);
  const double thermal_speed = std::sqrt(T0 / M);
  EXPECT_NEAR(d.mean_velocity[0], u0x, 1e-8 * thermal_speed);
  EXPECT_NEAR(d.mean_velocity[1], 0.0, 1e-8 * thermal_speed);
}

TEST(JumpKernel, EvolutionFollowsTheClosedForm)
{
  const auto             f = relaxation_scene("evolve");
  FokkerPlanckProblem<2> problem(f.scene);
  auto                   h       = problem.initial_condition();
  const double           tau     = problem.units().time;
  double                 worst_T = 0, worst_mean = 0, worst_mass = 0;
  unsigned int           calls = 0;
  integrate_linear_system(
      problem.mass_matrix(),
      problem.discrete_operator(),
      problem.time_settings(f.scene.time),
      problem.dof_weights(),
      0.0,
      {0.5, 1.0, 2.0, 4.0},
      h,
      [&](const double                  t,
          const dealii::Vector<double> &y,
          const TimeIntegrationStatistics &)
      {
        ++calls;
        const auto   d       = problem.diagnostics(y, t);
        const double e       = std::exp(-nu * t * tau);
        const double mean    = u0x * (1 - e);
        const double second  = (1 - e) * (2 * T0 / M + u0x * u0x) + e * 2 * Ti / M;
        const double T_exact = 0.5 * M * (second - mean * mean);
        worst_T              = std::max(worst_T, std::abs(d.T_tr / T_exact - 1));
        worst_mean           = std::max(worst_mean,
                              std::abs(d.mean_velocity[0] - mean) / std::sqrt(T0 / M));
        worst_mass           = std::max(worst_mass, std::abs(d.mass - 1));
      });
  std::cout << "evolution: max |T_tr/T_exact - 1| = " << worst_T
            << ", max |<V_x> - exact| / thermal speed = " << worst_mean
            << ", max |mass - 1| = " << worst_mass << "\n";
  EXPECT_EQ(calls, 5u);
  EXPECT_LT(worst_T, 1e-5);
  EXPECT_LT(worst_mean, 1e-5);
  EXPECT_LT(worst_mass, 1e-10);
}

TEST(JumpKernel, AutocorrelationIsExponential)
{
  const auto                f = relaxation_scene("stationary");
  FokkerPlanckProblem<2>    problem(f.scene);
  const auto                h     = problem.stationary_solution();
  const std::vector<double> times = {10.0, 30.0, 60.0, 100.0};
  const auto c = fe_velocity_autocorrelation(problem, h, times, f.scene.time);
  std::cout << "C(0) M/T_0 = " << c.C0 * M / T0
            << ", decay rate / nu = " << c.initial_decay_rate / nu
            << ", D_tr M nu/T_0 = " << c.D_tr * M * nu / T0 << "\n";
  EXPECT_NEAR(c.C0 * M / T0, 1.0, 1e-7);
  EXPECT_NEAR(c.initial_decay_rate / nu, 1.0, 1e-10);
  EXPECT_NEAR(c.D_tr * M * nu / T0, 1.0, 1e-7);
  ASSERT_EQ(c.C.size(), times.size() + 1);
  for (std::size_t i = 1; i < c.t.size(); ++i)
    EXPECT_NEAR(c.C[i] / (c.C0 * std::exp(-nu * c.t[i])), 1.0, 1e-9)
        << "t = " << c.t[i];
}

TEST(JumpKernel, SpectrumIsZeroAndMinusTheRate)
{
  const auto             f = relaxation_scene("stationary");
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             lambda =
      slowest_modes(problem.mass_matrix(), problem.discrete_operator(), 3);
  const double rate = nu * problem.units().time; // scaled
  EXPECT_NEAR(lambda[0].real(), 0.0, 1e-9);
  for (unsigned int i = 1; i < 3; ++i)
    EXPECT_NEAR(lambda[i].real() / rate, -1.0, 1e-9) << "mode " << i;
}
