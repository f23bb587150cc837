// The relaxation spectrum of the Ornstein-Uhlenbeck operator (bath + Langevin
// gas) is known exactly: in units of Gamma/M the generalised eigenvalues are
// lambda = -(n_x + n_y), n_x, n_y >= 0 (Hermite functions times the Gaussian),
// with multiplicities 1, 2, 3, ... The FE operator must reproduce them; the
// slowest nonzero rate, 1, is the exponential decay rate Gamma/M of C(t)
// (Eq. cdit). The boltzmann operator's temperature mode (50 s and 70 s) is in
// solver_boltzmann_slow_test.cc.
#include <solver/fokker_planck.h>
#include <solver/spectrum.h>
#include <tests/support/unit_scenes.h>

#include <gtest/gtest.h>

using namespace granbath;

namespace
{
  void
  check_ou_spectrum(const std::string &unknown, const double tolerance)
  {
    auto                   f = granbath::testing::make_scene(R"(
set Task = stationary
subsection Physics
  set Intruder mass = 25
end
subsection Discretization
  set Unknown = )" + unknown + R"(
end
)");
    FokkerPlanckProblem<2> problem(f.scene);
    const auto             lambda =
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

// The default 0.5-cell mesh of the paper's physics at M = 2 with the full
// collision operator: with 8 modes ARPACK returns four values at -1.0965 from
// the Gaussian-weighted M's numerical null space (residuals 4e-9 to 1.5e-8,
// dense QZ condition numbers 1e25; solver/spectrum.cc). slowest_modes refuses
// them rather than report them as relaxation rates.
TEST(RelaxationSpectrum, RefusesValuesOfTheMassMatrixNullSpace)
{
  auto f = granbath::testing::boltzmann_M2_scene("set Task = stationary\n");
  FokkerPlanckProblem<2> problem(f.scene);
  EXPECT_THROW(slowest_modes(problem.mass_matrix(), problem.discrete_operator(), 8),
               dealii::ExceptionBase);
}
