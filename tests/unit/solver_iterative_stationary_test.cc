// The iterative stationary solve (Discretization/Stationary solver =
// iterative: GMRES with BoomerAMG on the pinned operator, solver/
// iterative_solver.h) against the direct one (UMFPACK on the same system)
// and against exact answers that do not go through either:
//  - 3D bath + Langevin gas with the Gaussian-ratio unknown: the discrete
//    equilibrium is exact, so T_tr is the 3D Langevin theory (docs/physics.md,
//    "Three dimensions") to round-off, and mass and a2 are 1 and 0; an
//    iterative solve that stopped early, or solved another system, misses it;
//  - 3D Langevin with the density unknown (the operator far from symmetric)
//    and 3D Kramers-Moyal (profile-ratio and density): T_tr, a2 and mass of
//    the iterative solve equal the direct solve's, T_tr to 1e-10 relative
//    (the criterion the GMRES tolerance was chosen for, docs/benchmarks.md);
//  - the same in 2D, and a stationary solve with a source (two GMRES solves
//    and the mass fixed by h = hp + t h0);
//  - 'auto' takes the iterative solve in 3D, and in 2D exactly where the
//    memory guard's LU estimate exceeds the budget.
#include <solver/fokker_planck.h>
#include <solver/resources.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>

using namespace granbath;

namespace
{
  /// Hard spheres (d = 3) or hard disks (d = 2) at mass \p M with a bath and
  /// \p model, a stationary solve on \p degree with \p unknown, and
  /// \p solver.
  std::string
  scene(const unsigned int dimension,
        const double       M,
        const std::string &model,
        const unsigned int degree,
        const std::string &unknown,
        const std::string &solver,
        const std::string &extra = "")
  {
    return "set Task = stationary\nsubsection Physics\n  set Dimension = " +
           std::to_string(dimension) +
           "\n  set Gas particle mass = 1\n  set Gas particle radius = 0.01\n"
           "  set Intruder radius = 0.01\n  set Restitution coefficient = 0.8\n"
           "  set Packing fraction = 0.01\n  set Bath temperature = 1\n"
           "  set Bath drag = 0.1\n  set Intruder mass = " +
           std::to_string(M) +
           "\nend\nsubsection Effects\n  set Bath = true\n  set Gas model = " + model +
           "\nend\nsubsection Discretization\n  set Element degree = " +
           std::to_string(degree) + "\n  set Unknown = " + unknown +
           "\n  set Stationary solver = " + solver +
           "\nend\nsubsection Mesh\n  set Cells per thermal speed = 1\n"
           "  set Number of thermal speeds = 8\nend\n"
           "subsection Output\n  set Progress = false\nend\n" +
           extra;
  }

  struct Solve
  {
    Diagnostics  d;
    bool         iterative  = false;
    unsigned int iterations = 0;
  };

  template <int dim>
  Solve
  stationary(const std::string &text)
  {
    const auto                     f = granbath::testing::make_scene(text);
    const FokkerPlanckProblem<dim> problem(f.scene);
    const dealii::Vector<double>   h = problem.stationary_solution();
    return {problem.diagnostics(h, 0),
            problem.stationary_solve_is_iterative(),
            problem.stationary_iterations()};
  }

  /// The iterative solve of the scene agrees with the direct one: T_tr to
  /// 1e-10 relative, a2 to 1e-9 relative, the mass to 1e-12.
  template <int dim>
  void
  expect_iterative_matches_direct(const unsigned int dimension,
                                  const double       M,
                                  const std::string &model,
                                  const unsigned int degree,
                                  const std::string &unknown)
  {
    const Solve direct =
        stationary<dim>(scene(dimension, M, model, degree, unknown, "direct"));
    const Solve iterative =
        stationary<dim>(scene(dimension, M, model, degree, unknown, "iterative"));
    const std::string what = std::to_string(dimension) + "D " + model + " Q" +
                             std::to_string(degree) + " " + unknown;
    EXPECT_FALSE(direct.iterative) << what;
    EXPECT_EQ(direct.iterations, 0u) << what;
    ASSERT_TRUE(iterative.iterative) << what;
    // Tens of iterations, not hundreds (measured 10-40).
    EXPECT_GT(iterative.iterations, 0u) << what;
    EXPECT_LT(iterative.iterations, 150u) << what;
    EXPECT_NEAR(iterative.d.T_tr / direct.d.T_tr, 1.0, 1e-10) << what;
    // a2, a fourth moment, weighs the tails where the residual's share is
    // largest: 1e-9 relative (7.5e-10 measured, 2D Kramers-Moyal).
    EXPECT_NEAR(iterative.d.a2, direct.d.a2, 1e-10 + 1e-9 * std::abs(direct.d.a2))
        << what;
    EXPECT_NEAR(iterative.d.mass, 1.0, 1e-12) << what;
    EXPECT_NEAR(direct.d.mass, 1.0, 1e-12) << what;
    std::printf("%s: T_tr %.12g (direct %.12g, relative difference %.2g), a2 %.3g "
                "(%.3g), %u iterations\n",
                what.c_str(),
                iterative.d.T_tr,
                direct.d.T_tr,
                iterative.d.T_tr / direct.d.T_tr - 1,
                iterative.d.a2,
                direct.d.a2,
                iterative.iterations);
  }
} // namespace

TEST(IterativeStationarySolve, ThreeDimensionalLangevinReachesTheExactTheory)
{
  const std::string text = scene(3, 100, "langevin", 2, "gaussian-ratio", "iterative");
  const auto        f    = granbath::testing::make_scene(text);
  const double      T_theory = f.scene.reference_theory().T_tr;
  const Solve       s        = stationary<3>(text);
  ASSERT_TRUE(s.iterative);
  EXPECT_NEAR(s.d.T_tr / T_theory, 1.0, 1e-10);
  EXPECT_NEAR(s.d.a2, 0.0, 1e-9);
  EXPECT_NEAR(s.d.mass, 1.0, 1e-12);
}

TEST(IterativeStationarySolve, MatchesTheDirectSolveInThreeDimensions)
{
  expect_iterative_matches_direct<3>(3, 100, "langevin", 2, "density");
  expect_iterative_matches_direct<3>(3, 25, "kramers-moyal", 2, "profile-ratio");
  expect_iterative_matches_direct<3>(3, 25, "kramers-moyal", 2, "density");
}

TEST(IterativeStationarySolve, MatchesTheDirectSolveInTwoDimensions)
{
  expect_iterative_matches_direct<2>(2, 100, "langevin", 4, "density");
  expect_iterative_matches_direct<2>(2, 5, "kramers-moyal", 4, "profile-ratio");
}

TEST(IterativeStationarySolve, SourceAndMassAsTheDirectSolve)
{
  // A source that integrates to zero (a Gaussian bump minus a wider one of
  // the same mass) moves the stationary state away from the null space:
  // the particular solution hp takes a second GMRES solve.
  const auto source = [](const dealii::Point<3> &v)
  {
    const double r2 = v.norm_square();
    return std::exp(-r2) / std::pow(M_PI, 1.5) -
           std::exp(-r2 / 4) / std::pow(4 * M_PI, 1.5);
  };
  double T[2] = {0, 0}, mass[2] = {0, 0};
  for (const int iterative : {0, 1})
  {
    const auto f = granbath::testing::make_scene(
        scene(3, 100, "langevin", 2, "density", iterative ? "iterative" : "direct"));
    const FokkerPlanckProblem<3> problem(f.scene);
    const dealii::Vector<double> h = problem.stationary_solution(source, 0.5);
    const Diagnostics            d = problem.diagnostics(h, 0);
    T[iterative]                   = d.T_tr;
    mass[iterative]                = d.mass;
    EXPECT_NEAR(problem.discrete_mass(h), 0.5, 1e-13);
  }
  EXPECT_NEAR(T[1] / T[0], 1.0, 1e-10);
  EXPECT_NEAR(mass[1], mass[0], 1e-12);
}

namespace
{
  /// The memory estimate of the stationary task's problem and whether it
  /// iterates, for \p solver and a budget of \p budget GB.
  template <int dim>
  std::pair<double, bool>
  guard(const std::string &solver, const std::string &budget)
  {
    auto f = granbath::testing::make_scene(
        scene(dim,
              100,
              "langevin",
              dim == 3 ? 2 : 4,
              "gaussian-ratio",
              solver,
              "subsection Resources\n  set Memory budget = " + budget + "\nend\n"));
    // What solve_scene says of a stationary task: the guard counts its LU
    // and the mass matrix's Cholesky, and no stage factorisations.
    f.scene.held_factorizations = stationary_factorizations;
    const FokkerPlanckProblem<dim> problem(f.scene);
    return {problem.memory_estimate().bytes, problem.stationary_solve_is_iterative()};
  }
} // namespace

TEST(IterativeStationarySolve, AutoIteratesInThreeDimensionsAndWhereTheLuDoesNotFit)
{
  // 3D: iterative whatever the budget (the faster at Q2-Q4, measured).
  EXPECT_TRUE(guard<3>("auto", "100").second);
  EXPECT_FALSE(guard<3>("direct", "100").second);
  // 2D: the LU where it fits; GMRES where only GMRES does.
  const auto [direct, direct_iterates]       = guard<2>("direct", "100");
  const auto [iterative, iterative_iterates] = guard<2>("iterative", "100");
  EXPECT_FALSE(direct_iterates);
  EXPECT_TRUE(iterative_iterates);
  ASSERT_LT(iterative, direct);
  EXPECT_FALSE(guard<2>("auto", "100").second);
  const std::string between = std::to_string(0.5 * (direct + iterative) / 1e9);
  const auto [auto_bytes, auto_iterates] = guard<2>("auto", between);
  EXPECT_TRUE(auto_iterates);
  EXPECT_DOUBLE_EQ(auto_bytes, iterative);
  // Neither fits: the guard stops with the iterative estimate.
  const std::string below = std::to_string(0.5 * iterative / 1e9);
  try
  {
    guard<2>("auto", below);
    FAIL() << "a budget below both estimates passed the guard";
  }
  catch (const std::exception &e)
  {
    EXPECT_NE(std::string(e.what()).find("GMRES and its preconditioner"),
              std::string::npos)
        << e.what();
  }
}

TEST(IterativeStationarySolve, JumpKernelRefusesIterativeInOneLine)
{
  const auto f =
      granbath::testing::make_scene(scene(2, 2, "boltzmann", 2, "auto", "iterative"));
  try
  {
    const FokkerPlanckProblem<2> problem(f.scene);
    FAIL() << "a jump kernel with Stationary solver = iterative ran";
  }
  catch (const std::exception &e)
  {
    const std::string message = e.what();
    EXPECT_NE(message.find("Discretization/Stationary solver = iterative"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("auto or direct"), std::string::npos) << message;
  }
}
