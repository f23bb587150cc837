// The full linear Boltzmann operator for hard spheres (d = 3, Gas model =
// boltzmann; the inner rule: solver/jump_assembly_3d.cc), exact facts of the
// master equation (docs/physics.md) at M = 2, where the kernel is widest:
//  - mass conservation by the discrete operator itself, 1^T K = 0;
//  - alpha = 1: the stationary state is the Maxwellian at T_b; the
//    Gaussian-ratio unknown holds it exactly in the FE space (h = 1), so what
//    is left is the operator's quadrature, which converges with the mesh;
//  - no bath: the Maxwellian at T* = (1+alpha) M T_g/(2M + (1-alpha) m).
// As in d = 2 (solver_boltzmann_slow_test.cc), jumps leaving the domain are
// dropped from gain and loss alike, so the exact state of the discrete
// problem is the Maxwellian restricted to the domain (the cube of 6 thermal
// speeds): the tests compare with its moments. Q2 meshes of 7^3 and 10^3
// cells (3375 and 9261 dofs; 30 s and 150 s, 0.6 and 3.5 GB on 2 cores;
// docs/effect_boltzmann.md, "Three dimensions"). Label slow.
#include <solver/fokker_planck.h>
#include <tests/support/scene_builder.h>
#include <tests/support/truncated_maxwellian.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

using namespace granbath;

namespace
{
  granbath::testing::SceneFixture
  spheres_at_M2(const double       alpha,
                const bool         bath,
                const double       cells_per_speed,
                const unsigned int speeds = 6)
  {
    return granbath::testing::make_scene(R"(
set Task = stationary
subsection Physics
  set Dimension               = 3
  set Gas particle mass       = 1
  set Gas particle radius     = 0.01
  set Intruder radius         = 0.01
  set Intruder mass           = 2
  set Restitution coefficient = )" + std::to_string(alpha) +
                                         R"(
  set Packing fraction        = 0.01
  set Bath temperature        = 1
  set Bath drag               = 0.1
end
subsection Effects
  set Bath      = )" + std::string(bath ? "true" : "false") +
                                         R"(
  set Gas model = boltzmann
end
subsection Mesh
  set Number of thermal speeds = )" + std::to_string(speeds) +
                                         R"(
  set Cells per thermal speed  = )" + std::to_string(cells_per_speed) +
                                         R"(
end
subsection Discretization
  set Element degree = 2
  set Unknown        = gaussian-ratio
end
subsection Output
  set Progress = false
end
)");
  }

  /// The stationary T_tr/T - 1 and a2 minus the truncated Maxwellian's at T.
  std::pair<double, double>
  maxwellian_errors(const granbath::testing::SceneFixture &f, const double T)
  {
    FokkerPlanckProblem<3> problem(f.scene);
    const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
    const auto             exact = granbath::testing::truncated_maxwellian(
        problem.domain_half_width() * std::sqrt(problem.units().T_ref / T), 3);
    std::cout << "T_tr/T - 1 = " << d.T_tr / T - 1 << " (truncated " << exact.first
              << "), a2 = " << d.a2 << " (" << exact.second
              << "), mass - 1 = " << d.mass - 1 << ", " << problem.n_dofs()
              << " dofs, assembly " << problem.assembly_time_s() << " s\n";
    EXPECT_NEAR(d.mass, 1.0, 1e-12);
    return {d.T_tr / T - 1 - exact.first, d.a2 - exact.second};
  }
} // namespace

TEST(Boltzmann3D, DiscreteOperatorConservesMass)
{
  // 1^T K = 0 for any P: the column sums of gain and loss cancel, to
  // round-off against the loss's scale (the diagonal).
  const auto             g = spheres_at_M2(0.8, false, 0.5, 4);
  FokkerPlanckProblem<3> problem(g.scene);
  const auto            &K = problem.discrete_operator();
  dealii::Vector<double> ones(K.m()), sums(K.m());
  ones = 1.0;
  K.Tvmult(sums, ones);
  double diagonal = 0;
  for (unsigned int i = 0; i < K.m(); ++i)
    diagonal = std::max(diagonal, std::abs(K.sparse().diag_element(i)));
  std::cout << "max |column sum| = " << sums.linfty_norm()
            << ", max |diagonal| = " << diagonal << "\n";
  EXPECT_LT(sums.linfty_norm(), 1e-13 * diagonal);
}

TEST(Boltzmann3D, ElasticGasKeepsTheBathMaxwellianAndConvergesWithTheMesh)
{
  const auto coarse = maxwellian_errors(spheres_at_M2(1.0, true, 0.5), 1.0);
  const auto fine   = maxwellian_errors(spheres_at_M2(1.0, true, 0.75), 1.0);
  EXPECT_LT(std::abs(fine.first), 3e-7);
  EXPECT_LT(std::abs(fine.second), 1e-6);
  // The quadrature's error falls by two decades and more from 7 to 10
  // cells per axis (measured 9.2e-5 -> 1.2e-7 in T_tr).
  EXPECT_LT(std::abs(fine.first), 1e-2 * std::abs(coarse.first));
}

TEST(Boltzmann3D, WithoutBathTheEffectiveMassMaxwellian)
{
  const double alpha = 0.8, M = 2;
  const auto   f      = spheres_at_M2(alpha, false, 0.75);
  const double T_g    = f.scene.gas_state().T_g;
  const double T_star = (1 + alpha) * M * T_g / (2 * M + (1 - alpha) * 1.0);
  const auto   e      = maxwellian_errors(f, T_star);
  EXPECT_LT(std::abs(e.first), 1e-6);
  EXPECT_LT(std::abs(e.second), 1e-5);
}
