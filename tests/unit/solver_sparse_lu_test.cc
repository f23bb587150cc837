// The stage solves of the time integrator (solver/sparse_lu.h,
// solver/time_integrator.h): SparseLU with UMFPACK's default control is deal.II's
// SparseDirectUMFPACK bitwise (so the stationary solves did not change); without
// iterative refinement it still solves a stage matrix M - gamma K to a small residual,
// also when it reuses another stage matrix's analysis; and the direct and
// ILU(0) stage solves give the same Ornstein-Uhlenbeck transient, at its
// exact solution's distance. The mass matrix's Cholesky factorisation
// (solver/sparse_cholesky.h) solves as the LU does and falls back to it for a
// matrix that is not symmetric positive definite; steps aligned on the
// output times (Time stepping/Align steps) give the same transient with
// fewer factorisations. The dense LU of a jump kernel's wide pattern
// (DenseSolver) solves as the near-field GMRES does.
#include <solver/discrete_operator.h>
#include <solver/fokker_planck.h>
#include <solver/sparse_cholesky.h>
#include <solver/sparse_lu.h>
#include <solver/time_integrator.h>
#include <tests/support/scene_builder.h>

#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/sparse_direct.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <utility>
#include <vector>

using namespace granbath;
using granbath::testing::make_scene;

namespace
{
  const std::string hot_offset = R"(
set Task = evolve
subsection Physics
  set Intruder mass = 100
end
subsection Initial condition
  set Temperature   = 1
  set Mean velocity = 0.1, 0.05
end
subsection Output
  set Progress = false
end
)";

  /// M - gamma K on the mass matrix's pattern (local operator).
  dealii::SparseMatrix<double>
  stage_matrix(const FokkerPlanckProblem<2> &problem, const double gamma)
  {
    dealii::SparseMatrix<double> A(problem.mass_matrix().get_sparsity_pattern());
    A.copy_from(problem.mass_matrix());
    A.add(-gamma, problem.discrete_operator().sparse());
    return A;
  }

  double
  relative_residual(const dealii::SparseMatrix<double> &A,
                    const dealii::Vector<double>       &x,
                    const dealii::Vector<double>       &b)
  {
    dealii::Vector<double> r(b.size());
    A.vmult(r, x);
    r -= b;
    return r.l2_norm() / b.l2_norm();
  }

  dealii::Vector<double>
  right_hand_side(const unsigned int n)
  {
    dealii::Vector<double> b(n);
    for (unsigned int i = 0; i < n; ++i)
      b(i) = 1.0 + std::sin(0.37 * i);
    return b;
  }
  /// The problem's start integrated through \p outputs with \p time; the
  /// diagnostics at the last output time and the integration's statistics.
  std::pair<Diagnostics, TimeIntegrationStatistics>
  integrate(const FokkerPlanckProblem<2> &problem,
            const TimeSteppingSettings   &time,
            const std::vector<double>    &outputs)
  {
    auto        h = problem.initial_condition();
    Diagnostics last{};
    const auto  stats = integrate_linear_system(problem.mass_matrix(),
                                               problem.discrete_operator(),
                                               problem.time_settings(time),
                                               problem.dof_weights(),
                                               0.0,
                                               outputs,
                                               h,
                                               [&](double                        t,
                                                   const dealii::Vector<double> &y,
                                                   const TimeIntegrationStatistics &)
                                               { last = problem.diagnostics(y, t); });
    return {last, stats};
  }
} // namespace

TEST(SparseLU, DefaultControlIsDealIIsUmfpackBitwise)
{
  auto                   f = make_scene(hot_offset);
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             A = stage_matrix(problem, 0.05);
  const auto             b = right_hand_side(A.m());

  dealii::SparseDirectUMFPACK reference;
  reference.initialize(A);
  dealii::Vector<double> expected(b.size()), x(b.size());
  reference.vmult(expected, b);

  SparseLU lu;
  lu.initialize(A);
  lu.vmult(x, b);
  for (unsigned int i = 0; i < x.size(); ++i)
    ASSERT_EQ(x(i), expected(i)) << "entry " << i;
}

TEST(SparseLU, StageSolvesWithoutRefinementAndWithReusedAnalysis)
{
  auto                   f = make_scene(hot_offset);
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             b = right_hand_side(problem.n_dofs());
  SparseLU               lu;
  // Stage matrices from a tiny step to one far beyond the relaxation time
  // (M - gamma K is then nearly -gamma K, singular in the limit).
  for (const double gamma : {1e-6, 1e-3, 0.05, 2.0, 50.0})
  {
    const auto A = stage_matrix(problem, gamma);
    lu.initialize(A, SparseLU::Refinement::none, true);
    dealii::Vector<double> x(b.size());
    lu.vmult(x, b);
    EXPECT_LT(relative_residual(A, x, b), 1e-11) << "gamma " << gamma;

    SparseLU fresh;
    fresh.initialize(A, SparseLU::Refinement::none);
    dealii::Vector<double> y(b.size());
    fresh.vmult(y, b);
    y -= x;
    EXPECT_LT(y.linfty_norm(), 1e-10 * x.linfty_norm()) << "gamma " << gamma;
  }
}

TEST(SparseLU, DirectAndIluStageSolvesGiveTheSameExactTransient)
{
  auto                   f = make_scene(hot_offset);
  FokkerPlanckProblem<2> problem(f.scene);
  double                 L2[2]     = {0, 0};
  double                 T_tr[2]   = {0, 0};
  long                   krylov[2] = {0, 0};
  int                    k         = 0;
  for (const std::string preconditioner : {"direct", "ilu"})
  {
    TimeSteppingSettings time = f.scene.time;
    time.preconditioner =
        parse_choice(preconditioner, TimeSteppingSettings::preconditioner_words);
    const auto [last, stats] = integrate(problem, time, {1.0});
    L2[k]                    = last.L2_exact_relative;
    T_tr[k]                  = last.T_tr;
    krylov[k]                = stats.n_krylov_iterations;
    EXPECT_NEAR(last.mass, 1.0, 1e-12) << preconditioner;
    ++k;
  }
  std::printf("direct: L2 relative %.3e, T_tr %.12f, %ld Krylov iterations; "
              "ilu: %.3e, %.12f, %ld\n",
              L2[0],
              T_tr[0],
              krylov[0],
              L2[1],
              T_tr[1],
              krylov[1]);
  // Both are at the discretisation's distance from the exact transient
  // (Q4 hot offset: 1.8e-5 relative, docs/benchmarks.md) and agree far
  // below it: the stage solve is not what limits the answer.
  EXPECT_LT(L2[0], 5e-5);
  EXPECT_NEAR(L2[0], L2[1], 1e-3 * L2[0]);
  EXPECT_NEAR(T_tr[0], T_tr[1], 1e-9);
  // The exact factorisation's answer is taken without GMRES at nearly every
  // stage; ILU(0) needs several iterations per stage.
  EXPECT_LT(krylov[0], krylov[1] / 4);
}

TEST(SparseCholesky, MassMatrixIsFactorisedByCholeskyAndSolvesAsTheLU)
{
  auto                   f = make_scene(hot_offset);
  FokkerPlanckProblem<2> problem(f.scene);
  const auto            &M = problem.mass_matrix();
  const auto             b = right_hand_side(M.m());
  SparseCholesky         cholesky;
  cholesky.initialize(M);
  EXPECT_TRUE(cholesky.is_cholesky());
  dealii::Vector<double> x(b.size()), y(b.size());
  cholesky.vmult(x, b);
  EXPECT_LT(relative_residual(M, x, b), 1e-13);
  SparseLU lu;
  lu.initialize(M, SparseLU::Refinement::none);
  lu.vmult(y, b);
  y -= x;
  EXPECT_LT(y.linfty_norm(), 1e-12 * x.linfty_norm());
}

TEST(SparseCholesky, FallsBackToTheLUForNonSymmetricOrIndefiniteMatrices)
{
  auto                   f = make_scene(hot_offset);
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             b = right_hand_side(problem.n_dofs());
  // M - gamma K: K is not symmetric.
  const auto     A = stage_matrix(problem, 0.05);
  SparseCholesky nonsymmetric;
  nonsymmetric.initialize(A);
  EXPECT_FALSE(nonsymmetric.is_cholesky());
  dealii::Vector<double> x(b.size());
  nonsymmetric.vmult(x, b);
  EXPECT_LT(relative_residual(A, x, b), 1e-11);
  // M - c I, symmetric with eigenvalues of both signs.
  dealii::SparseMatrix<double> S(problem.mass_matrix().get_sparsity_pattern());
  S.copy_from(problem.mass_matrix());
  double largest = 0;
  for (unsigned int i = 0; i < S.m(); ++i)
    largest = std::max(largest, S.diag_element(i));
  for (unsigned int i = 0; i < S.m(); ++i)
    S.diag_element(i) -= 0.5 * largest;
  SparseCholesky indefinite;
  indefinite.initialize(S);
  EXPECT_FALSE(indefinite.is_cholesky());
  indefinite.vmult(x, b);
  EXPECT_LT(relative_residual(S, x, b), 1e-10);
}

TEST(AlignedSteps, SameTransientWithFewerFactorisations)
{
  auto                   f = make_scene(hot_offset);
  FokkerPlanckProblem<2> problem(f.scene);
  std::vector<double>    outputs;
  for (int k = 1; k <= 10; ++k)
    outputs.push_back(0.1 * k);
  double L2[2] = {0, 0}, T_tr[2] = {0, 0};
  long   factorizations[2] = {0, 0}, steps[2] = {0, 0};
  int    k = 0;
  for (const bool align : {false, true})
  {
    TimeSteppingSettings time = f.scene.time;
    time.align_steps          = align;
    time.preconditioner       = TimeSteppingSettings::Preconditioner::direct;
    const auto [last, stats]  = integrate(problem, time, outputs);
    L2[k]                     = last.L2_exact_relative;
    T_tr[k]                   = last.T_tr;
    factorizations[k]         = stats.n_factorizations;
    steps[k]                  = stats.n_steps;
    EXPECT_NEAR(last.mass, 1.0, 1e-12);
    ++k;
  }
  std::printf("ARKODE's stop time: %ld steps, %ld factorisations, L2 relative %.3e; "
              "aligned: %ld, %ld, %.3e\n",
              steps[0],
              factorizations[0],
              L2[0],
              steps[1],
              factorizations[1],
              L2[1]);
  // The same answer at the discretisation's distance from the exact
  // transient (the time error is far below it at the default tolerance)...
  EXPECT_LT(L2[1], 5e-5);
  EXPECT_NEAR(L2[0], L2[1], 1e-2 * L2[0]);
  EXPECT_NEAR(T_tr[0], T_tr[1], 1e-7);
  // ... with no short last step per output interval: fewer factorisations.
  EXPECT_LT(factorizations[1], factorizations[0]);
}

TEST(DenseSolver, SolvesAWidePatternAsTheNearFieldGmresDoes)
{
  // A jump kernel's operator at small M: a pattern coupling every dof (here
  // 60% of n^2, random entries), a dominant near field on a band and a
  // rank-2 part, as the boltzmann operator's loss and gain have. The dense LU
  // with one refinement step and the near-field preconditioned GMRES (tolerance
  // 1e-13) solve it to the same x; OperatorSolver picks the dense one.
  const unsigned int             n = 400;
  dealii::DynamicSparsityPattern wide(n), band(n);
  std::mt19937                   random(7);
  std::uniform_real_distribution uniform(0.0, 1.0);
  for (unsigned int i = 0; i < n; ++i)
    for (unsigned int j = 0; j < n; ++j)
    {
      const bool near = (i > j ? i - j : j - i) <= 3;
      if (near)
        band.add(i, j);
      if (near || uniform(random) < 0.6)
        wide.add(i, j);
    }
  dealii::SparsityPattern wide_pattern, band_pattern;
  wide_pattern.copy_from(wide);
  band_pattern.copy_from(band);
  dealii::SparseMatrix<double> A(wide_pattern);
  for (unsigned int i = 0; i < n; ++i)
    for (auto it = A.begin(i); it != A.end(i); ++it)
      it->value() = it->column() == i ? 4.0 + uniform(random)
                    : (i > it->column() ? i - it->column() : it->column() - i) <= 3
                        ? -0.5 * uniform(random)
                        : 0.4 * (uniform(random) - 0.5) / n;
  LowRank low_rank;
  for (unsigned int k = 0; k < 2; ++k)
  {
    low_rank.U.emplace_back(n);
    low_rank.V.emplace_back(n);
    for (unsigned int i = 0; i < n; ++i)
    {
      low_rank.U[k](i) = 0.1 * uniform(random);
      low_rank.V[k](i) = 0.1 * uniform(random) / n;
    }
  }
  ASSERT_TRUE(solves_densely(n, A.n_nonzero_elements()));

  dealii::Vector<double> b(n), x_dense(n), x_gmres(n), x_chosen(n), Ax(n);
  for (unsigned int i = 0; i < n; ++i)
    b(i) = std::sin(0.1 * i) + 0.5;
  DenseSolver dense;
  dense.initialize(A, low_rank);
  dense.vmult(x_dense, b);
  NearFieldSolver gmres;
  gmres.initialize(A, low_rank, band_pattern);
  gmres.vmult(x_gmres, b);
  OperatorSolver chosen;
  chosen.initialize(A, low_rank, &band_pattern);
  chosen.vmult(x_chosen, b);

  A.vmult(Ax, x_dense);
  low_rank.vmult_add(Ax, x_dense);
  Ax -= b;
  EXPECT_LT(Ax.l2_norm(), 1e-14 * b.l2_norm());
  dealii::Vector<double> difference = x_dense;
  difference -= x_gmres;
  EXPECT_LT(difference.l2_norm(), 1e-12 * x_gmres.l2_norm());
  difference = x_chosen;
  difference -= x_dense;
  EXPECT_EQ(difference.l2_norm(), 0.0);
}
