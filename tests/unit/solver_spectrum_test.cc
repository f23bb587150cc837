// The relaxation spectrum of the Ornstein-Uhlenbeck operator (bath + Langevin
// gas) is known exactly: in units of Gamma/M the generalised eigenvalues are
// lambda = -(n_x + n_y), n_x, n_y >= 0 (Hermite functions times the Gaussian),
// with multiplicities 1, 2, 3, ... The FE operator must reproduce them; the
// slowest nonzero rate, 1, is the exponential decay rate Gamma/M of C(t)
// (Eq. cdit).
#include <kernels/gaussian_closure.h>
#include <kernels/langevin.h>
#include <solver/fokker_planck.h>
#include <solver/spectrum.h>
#include <solver/time_integrator.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

using namespace granbath;

namespace
{
  void
  check_ou_spectrum(const std::string &unknown, const double tolerance)
  {
    auto                f = granbath::testing::make_scene(R"(
set Task = stationary
subsection Physics
  set Intruder mass = 25
end
subsection Discretization
  set Unknown = )" + unknown + R"(
end
)");
    FokkerPlanckProblem problem(f.scene);
    const auto          lambda =
        slowest_modes(problem.mass_matrix(), problem.discrete_operator(), 6);
    const double exact[] = {0, -1, -1, -2, -2, -2};
    for (unsigned int i = 0; i < 6; ++i)
    {
      std::cout << unknown << ": lambda_" << i << " = " << lambda[i] << "\n";
      EXPECT_NEAR(lambda[i].real(), exact[i], tolerance);
      EXPECT_NEAR(lambda[i].imag(), 0.0, tolerance);
    }
  }
} // namespace

TEST(RelaxationSpectrum, OrnsteinUhlenbeckGaussianRatio)
{
  check_ou_spectrum("gaussian-ratio", 1e-8);
}

TEST(RelaxationSpectrum, OrnsteinUhlenbeckDensity)
{
  check_ou_spectrum("density", 1e-6);
}

namespace
{
  /// The paper's physics at M = 2 with the full collision operator, 0.5 cells
  /// per thermal speed, and \p extra (the task, the start).
  granbath::testing::SceneFixture
  boltzmann_M2_scene(const std::string &extra)
  {
    return granbath::testing::make_scene(R"(
subsection Physics
  set Intruder mass = 2
end
subsection Effects
  set Gas model = boltzmann
end
subsection Mesh
  set Cells per thermal speed = 0.5
end
)" + extra);
  }
} // namespace

// The full linear Boltzmann operator at the paper's M = 2, hot start T = 2:
// T_tr(t) - T_tr(inf) decays at late times at the Gaussian closure's rate
// (kernels/gaussian_closure.h: 1.214 Gamma/M), not at the Langevin limit's
// 2 Gamma/M, and that rate is an eigenvalue of the operator (its slowest
// isotropic mode; only the mean velocity's pair is slower).
// The closure is exact where P is Maxwellian and here a2 = -0.0045: its rate
// within 1% (measured 0.4%, docs/effect_boltzmann.md "The temperature mode"). At
// t = 8..10 the faster isotropic modes are below 2e-3 of the slowest.
TEST(RelaxationSpectrum, BoltzmannTemperatureModeAtM2)
{
  auto                f = boltzmann_M2_scene(R"(set Task = evolve
subsection Initial condition
  set Type        = gaussian
  set Temperature = 2
end
subsection Output
  set Progress = false
end
)");
  FokkerPlanckProblem problem(f.scene);
  std::vector<double> T;
  auto                h = problem.initial_condition();
  integrate_linear_system(problem.mass_matrix(),
                          problem.discrete_operator(),
                          problem.time_settings(f.scene.time),
                          problem.dof_weights(),
                          0.0,
                          {8.0, 9.0, 10.0},
                          h,
                          [&](const double                  t,
                              const dealii::Vector<double> &y,
                              const TimeIntegrationStatistics &)
                          {
                            if (t > 0) // the callback sees the start too
                              T.push_back(problem.diagnostics(y, t).T_tr);
                          });
  ASSERT_EQ(T.size(), 3u);
  // Per relaxation time M/Gamma (the integrator's and the spectrum's unit).
  const double rate = std::log((T[0] - T[1]) / (T[1] - T[2]));
  const auto  &p    = f.scene.physics;
  const auto   gas  = kernels::gas_state(p);
  const double closure =
      kernels::gaussian_closure(p, gas, true, true).temperature_rate *
      kernels::langevin_theory(p, gas, true, true).relaxation_time();
  const auto lambda =
      slowest_modes(problem.mass_matrix(), problem.discrete_operator(), 8);
  double nearest = lambda[0].real();
  for (const auto &l : lambda)
  {
    std::cout << "lambda = " << l << "\n";
    if (std::abs(-l.real() - rate) < std::abs(-nearest - rate))
      nearest = l.real();
  }
  std::cout << "T_tr(8, 9, 10) = " << T[0] << ", " << T[1] << ", " << T[2]
            << ": late rate " << rate << ", Gaussian closure " << closure
            << ", nearest eigenvalue " << nearest << "\n";
  EXPECT_NEAR(rate / closure, 1, 0.01);
  EXPECT_NEAR(-nearest / rate, 1, 2e-3);
  EXPECT_GT(2 - rate, 0.3 * 2); // the Langevin limit's rate is far off
}

// The default 0.5-cell mesh of the same physics: with 8 modes ARPACK returns
// four values at -1.0965 from the Gaussian-weighted M's numerical null space
// (residuals 4e-9 to 1.5e-8, dense QZ condition numbers 1e25; solver/spectrum.cc).
// slowest_modes refuses them rather than report them as relaxation rates.
TEST(RelaxationSpectrum, RefusesValuesOfTheMassMatrixNullSpace)
{
  auto                f = boltzmann_M2_scene("set Task = stationary\n");
  FokkerPlanckProblem problem(f.scene);
  EXPECT_THROW(slowest_modes(problem.mass_matrix(), problem.discrete_operator(), 8),
               dealii::ExceptionBase);
}

// The temperature mode against the Gaussian closure over the paper's masses:
// the closure's error is of the order of P's non-Gaussianity, so an
// eigenvalue of the boltzmann operator lies within |a2| (relative; a2 of the
// same operator's stationary state) of the closure's rate, while the
// Langevin limit's 2 is farther than that at every mass. Measured
// (docs/effect_boltzmann.md, "The temperature mode"): M = 5: 1.58741 against
// 1.58710, a2 = -0.0017; M = 25: 1.90134 against 1.90136, a2 = -3.2e-4;
// M = 100: 1.97441 against 1.97442, a2 = -7.7e-5.
TEST(RelaxationSpectrum, BoltzmannTemperatureModeIsTheClosuresOverMasses)
{
  for (const double M : {5.0, 25.0, 100.0})
  {
    auto                f = granbath::testing::make_scene(R"(
set Task = stationary
subsection Physics
  set Intruder mass = )" + std::to_string(M) +
                                           R"(
end
subsection Effects
  set Gas model = boltzmann
end
subsection Mesh
  set Cells per thermal speed = 1
  set Number of thermal speeds = 7
end
)");
    FokkerPlanckProblem problem(f.scene);
    const auto         &p   = f.scene.physics;
    const auto          gas = kernels::gas_state(p);
    const double        closure =
        kernels::gaussian_closure(p, gas, true, true).temperature_rate *
        kernels::langevin_theory(p, gas, true, true).relaxation_time();
    const double a2 = problem.diagnostics(problem.stationary_solution(), 0).a2;
    const auto   lambda =
        slowest_modes(problem.mass_matrix(), problem.discrete_operator(), 8);
    double nearest = lambda[0].real();
    for (const auto &l : lambda)
      if (std::abs(-l.real() - closure) < std::abs(-nearest - closure))
        nearest = l.real();
    std::cout << "M = " << M << ": closure " << closure << ", nearest eigenvalue "
              << nearest << ", a2 " << a2 << "\n";
    EXPECT_LT(std::abs(-nearest / closure - 1), std::abs(a2)) << "M = " << M;
    EXPECT_GT(std::abs(2 / closure - 1), std::abs(a2)) << "M = " << M;
  }
}
