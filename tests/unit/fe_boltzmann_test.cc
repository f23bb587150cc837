// The full linear Boltzmann operator (Gas model = boltzmann, experimental):
// exact facts of the master equation (docs/physics.md) it must reproduce.
//  - Mass conservation by the discrete operator itself: 1^T K = 0 (the column
//    sums of gain and loss cancel) for any P, to round-off.
//  - alpha = 1: the stationary state is the Maxwellian at T_b for any M, with
//    and without the bath; the Gaussian-ratio unknown holds it exactly in the
//    FE space (h = 1), so what is left is the quadrature of the operator.
//  - No bath: the Maxwellian at T* = (1+alpha) M T_g/(2M + (1-alpha) m).
// Small meshes (Q3, 6 thermal speeds) keep this test cheap; the accuracy on
// the default mesh is in docs/effect_boltzmann.md.
#include <fe/fokker_planck.h>
#include <kernels/gas.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace granbath;

namespace
{
  granbath::testing::SceneFixture
  boltzmann_scene(const double       M,
                  const double       alpha,
                  const bool         bath,
                  const std::string &unknown)
  {
    return granbath::testing::make_scene(R"(
set Task = stationary
subsection Physics
  set Intruder mass = )" + std::to_string(M) +
                                         R"(
  set Restitution coefficient = )" + std::to_string(alpha) +
                                         R"(
end
subsection Effects
  set Bath = )" + std::string(bath ? "true" : "false") +
                                         R"(
  set Gas model = boltzmann
end
subsection Mesh
  set Number of thermal speeds = 6
end
subsection Discretization
  set Element degree = 3
  set Unknown = )" + unknown + R"(
end
)");
  }
} // namespace

TEST(Boltzmann, DiscreteOperatorConservesMass)
{
  for (const double M : {2.0, 100.0})
  {
    const auto             f = boltzmann_scene(M, 0.8, true, "density");
    FokkerPlanckProblem    problem(f.scene);
    const auto            &K = problem.discrete_operator();
    dealii::Vector<double> ones(K.m()), sums(K.m());
    ones = 1.0;
    K.Tvmult(sums, ones);
    double scale = 0;
    for (auto it = K.sparse().begin(); it != K.sparse().end(); ++it)
      scale = std::max(scale, std::abs(it->value()));
    std::cout << "M = " << M
              << ": max |1^T K| / max |K_ij| = " << sums.linfty_norm() / scale << ", "
              << problem.n_dofs() << " dofs, assembly " << problem.assembly_time_s()
              << " s\n";
    EXPECT_LT(sums.linfty_norm(), 1e-13 * scale * std::sqrt(double(K.m())))
        << "M = " << M;
  }
}

TEST(Boltzmann, ElasticGasKeepsTheBathMaxwellian)
{
  for (const bool bath : {true, false})
  {
    const auto          f = boltzmann_scene(5, 1.0, bath, "gaussian-ratio");
    FokkerPlanckProblem problem(f.scene);
    const auto          d = problem.diagnostics(problem.stationary_solution(), 0.0);
    std::cout << "alpha = 1, M = 5, bath " << bath << ": T_tr/T_b - 1 = " << d.T_tr - 1
              << ", a2 = " << d.a2 << "\n";
    EXPECT_NEAR(d.T_tr, 1.0, 2e-5);
    EXPECT_NEAR(d.a2, 0.0, 2e-5);
    EXPECT_NEAR(d.mass, 1.0, 1e-12);
  }
}

TEST(Boltzmann, WithoutBathTheEffectiveMassMaxwellian)
{
  const double        M = 2, alpha = 0.8;
  const auto          f = boltzmann_scene(M, alpha, false, "density");
  FokkerPlanckProblem problem(f.scene);
  const auto          d      = problem.diagnostics(problem.stationary_solution(), 0.0);
  const double        T_g    = f.scene.gas_state().T_g;
  const double        T_star = (1 + alpha) * M * T_g / (2 * M + (1 - alpha) * 1.0);
  std::cout << "no bath, M = 2, alpha = 0.8: T_tr/T* - 1 = " << d.T_tr / T_star - 1
            << ", a2 = " << d.a2 << ", Langevin T_g' = " << (1 + alpha) * T_g / 2
            << "\n";
  EXPECT_NEAR(d.T_tr / T_star, 1.0, 1e-4);
  EXPECT_NEAR(d.a2, 0.0, 1e-4);
  // Not the Langevin answer (T_g' = (1+alpha) T_g/2): 5% away at M = 2.
  EXPECT_GT(std::abs(d.T_tr / ((1 + alpha) * T_g / 2) - 1), 0.02);
}
