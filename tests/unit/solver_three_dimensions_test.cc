// The FE solver in d = 3 (hard spheres: Physics/Dimension = 3), against the
// exact answers of the Ornstein-Uhlenbeck operators (bath, Langevin gas):
//  - the bath alone: the stationary state is the Maxwellian at T_b, and the
//    error of T_tr falls with the element degree (the density unknown, so
//    that nothing of the answer is put in by the weight);
//  - bath + Langevin gas: T_tr reaches the 3D Langevin theory, and with the
//    Gaussian-ratio unknown the discrete equilibrium is exact (mass, T_tr and
//    a2 to round-off: the weight's 3D normalisation (2 pi s^2)^(3/2));
//  - an evolve from an offset Gaussian follows the exact transient: each of
//    the three mean components decays as exp(-Gamma t);
//  - the kramers-moyal gas (+ bath, u = 0): its stationary flux vanishes, so
//    d ln P/dc = (D1_r - (div D2)_r - (gamma_b/M) c)/(D_par + gamma_b T_b/M^2)
//    with the kernels' 3D moments, integrated here by Gauss-Legendre over
//    the radius (no FE code): T_tr and a2 of the FE solve match it;
//  - the memory guard's 3D estimate of the sparse LU bounds the fill
//    UMFPACK reports for the same matrix.
#include <kernels/kramers_moyal.h>
#include <kernels/langevin.h>
#include <solver/fokker_planck.h>
#include <solver/scene_solve.h>
#include <solver/sparse_lu.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

using namespace granbath;

namespace
{
  /// Hard spheres (the 3D scenes' physics, parameters/include/) at M = 100,
  /// with \p effects and \p extra.
  std::string
  spheres(const std::string &effects, const std::string &extra)
  {
    return R"(
subsection Physics
  set Dimension               = 3
  set Gas particle mass       = 1
  set Gas particle radius     = 0.01
  set Intruder radius         = 0.01
  set Intruder mass           = 100
  set Restitution coefficient = 0.8
  set Packing fraction        = 0.01
  set Bath temperature        = 1
  set Bath drag               = 0.1
end
subsection Effects
)" + effects +
           R"(
end
subsection Output
  set Progress = false
end
)" + extra;
  }

  /// The stationary state of \p text: its diagnostics.
  Diagnostics
  stationary(const std::string &text)
  {
    const auto                   f = granbath::testing::make_scene(text);
    const FokkerPlanckProblem<3> problem(f.scene);
    const dealii::Vector<double> h = problem.stationary_solution();
    return problem.diagnostics(h, 0);
  }

  std::string
  mesh(const unsigned int degree,
       const std::string &unknown,
       const double       cells          = 1,
       const double       thermal_speeds = 6)
  {
    return "set Task = stationary\nsubsection Discretization\n  set Element degree = " +
           std::to_string(degree) + "\n  set Unknown = " + unknown +
           "\nend\nsubsection Mesh\n  set Cells per thermal speed = " +
           std::to_string(cells) +
           "\n  set Number of thermal speeds = " + std::to_string(thermal_speeds) +
           "\nend\n";
  }
} // namespace

TEST(ThreeDimensions, BathAloneConvergesToTheBathTemperature)
{
  const std::string effects  = "  set Bath = true\n  set Gas model = none";
  double            previous = 1;
  for (const unsigned int degree : {1u, 2u, 3u})
  {
    const Diagnostics d     = stationary(spheres(effects, mesh(degree, "density")));
    const double      error = std::abs(d.T_tr - 1.0);
    EXPECT_NEAR(d.mass, 1.0, 1e-10) << "degree " << degree;
    ASSERT_EQ(d.mean_velocity.size(), 3u);
    for (const double u : d.mean_velocity)
      EXPECT_LT(std::abs(u), 1e-10) << "degree " << degree;
    // p-convergence of a smooth Gaussian: each degree gains a factor.
    EXPECT_LT(error, previous / 5) << "degree " << degree;
    previous = error;
  }
  EXPECT_LT(previous, 1e-4);
}

TEST(ThreeDimensions, LangevinGasReachesTheThreeDimensionalTheory)
{
  const std::string effects = "  set Bath = true\n  set Gas model = langevin";
  const auto   f = granbath::testing::make_scene(spheres(effects, mesh(2, "density")));
  const double T_theory = f.scene.reference_theory().T_tr;
  // The 3D theory differs from the 2D formula (omega0 and gamma_g carry the
  // d): the 2D value of the same numbers is not the answer.
  EXPECT_GT(std::abs(T_theory - 1.0), 1e-2);

  const Diagnostics density = stationary(spheres(effects, mesh(3, "density")));
  EXPECT_NEAR(density.T_tr / T_theory, 1.0, 1e-4);
  EXPECT_NEAR(density.a2, 0.0, 1e-3);

  // 8 thermal speeds: the domain's truncation below 1e-10 (6 leave 7e-8).
  const Diagnostics ratio =
      stationary(spheres(effects, mesh(2, "gaussian-ratio", 1, 8)));
  EXPECT_NEAR(ratio.mass, 1.0, 1e-12);
  EXPECT_NEAR(ratio.T_tr / T_theory, 1.0, 1e-10);
  EXPECT_NEAR(ratio.a2, 0.0, 1e-9);
}

TEST(ThreeDimensions, EvolveFollowsTheExactTransient)
{
  const std::string  effects = "  set Bath = true\n  set Gas model = langevin";
  const std::string  extra   = R"(set Task = evolve
subsection Initial condition
  set Temperature   = 0.4
  set Mean velocity = 0.02, 0.01, -0.015
end
subsection Discretization
  set Element degree = 2
end
subsection Mesh
  set Adapt in time           = false
  set Cells per thermal speed = 0.75
end
subsection Accuracy
  set Error estimate = off
end
subsection Time stepping
  set End time           = 1
  set Output interval    = 0.5
  set Relative tolerance = 1e-6
end
)";
  const auto         f       = granbath::testing::make_scene(spheres(effects, extra));
  const auto         theory  = f.scene.reference_theory();
  SolveObserver<3>   quiet;
  const auto         s = solve_scene<3>(f.scene,
                                SolveKind::evolve,
                                AccuracySettings::parse_parameters(f.prm.get()),
                                nullptr,
                                quiet);
  const Diagnostics &d = s.last;
  ASSERT_EQ(d.mean_velocity.size(), 3u);
  const double decay    = std::exp(-theory.Gamma * d.t / theory.intruder_mass);
  const double start[3] = {0.02, 0.01, -0.015};
  for (unsigned int i = 0; i < 3; ++i)
    EXPECT_NEAR(d.mean_velocity[i],
                theory.mean_velocity[i] + (start[i] - theory.mean_velocity[i]) * decay,
                1e-6 * std::abs(start[i]))
        << "component " << i;
  EXPECT_NEAR(d.mass, 1.0, 1e-9);
  // Q2 at 0.75 cells per thermal speed: 4.1e-3 measured (Q3: 4.7e-4).
  EXPECT_LT(d.L2_exact_relative, 1e-2);
}

namespace
{
  /// T_tr and a2 of the radial zero-flux state of the 3D kramers-moyal gas
  /// and the bath at u = 0, over the whole space.
  std::pair<double, double>
  zero_flux_moments(const Scene &scene)
  {
    const auto                                &p = scene.physics;
    const kernels::KramersMoyalCoefficients<3> km(p, scene.gas_state());
    const double M = p.intruder_mass, gb = p.bath_drag, Tb = p.bath_temperature;
    const auto   slope = [&](const double c)
    {
      const kernels::JumpMoments<3> m = km({{c, 0.0, 0.0}});
      return (m.D1[0] - m.div_D2[0] - gb / M * c) / (m.D2[0][0] + gb * Tb / (M * M));
    };
    // Intervals uniform in ln(1 + c/c0) out to 1e4 c0, four Gauss-Legendre
    // points each; ln P accumulates interval by interval.
    const double c0   = std::sqrt(scene.reference_theory().T_tr / M) / 10;
    const double x[4] = {-0.8611363115940526,
                         -0.3399810435848563,
                         0.3399810435848563,
                         0.8611363115940526};
    const double w[4] = {
        0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
    const unsigned int n     = 4000;
    double             log_P = 0, m2 = 0, m4 = 0, mass = 0;
    for (unsigned int i = 0; i < n; ++i)
    {
      const double a = c0 * std::expm1(std::log1p(1e4) * i / n),
                   b = c0 * std::expm1(std::log1p(1e4) * (i + 1) / n);
      // ln P at the points: the start's value plus the integral from a.
      for (unsigned int q = 0; q < 4; ++q)
      {
        const double c    = 0.5 * (a + b) + 0.5 * (b - a) * x[q];
        double       rise = 0; // int_a^c slope, by the same rule on [a, c]
        for (unsigned int r = 0; r < 4; ++r)
          rise += 0.5 * (c - a) * w[r] * slope(0.5 * (a + c) + 0.5 * (c - a) * x[r]);
        const double weight = 0.5 * (b - a) * w[q] * std::exp(log_P + rise) * c * c;
        mass += weight;
        m2 += weight * c * c;
        m4 += weight * c * c * c * c;
      }
      for (unsigned int q = 0; q < 4; ++q)
        log_P += 0.5 * (b - a) * w[q] * slope(0.5 * (a + b) + 0.5 * (b - a) * x[q]);
    }
    const double c2 = m2 / mass, c4 = m4 / mass;
    return {M * c2 / 3, 3 * c4 / (5 * c2 * c2) - 1};
  }
} // namespace

TEST(ThreeDimensions, KramersMoyalMatchesItsZeroFluxProfile)
{
  const std::string effects = "  set Bath = true\n  set Gas model = kramers-moyal";
  const std::string physics = "subsection Physics\n  set Intruder mass = 25\nend\n";
  const auto        f       = granbath::testing::make_scene(
      spheres(effects, mesh(2, "density", 1, 8) + physics));
  const auto [T_ref, a2_ref] = zero_flux_moments(f.scene);
  // Not the Langevin answer: KM-2 at M = 25 is colder and non-Gaussian.
  EXPECT_GT(std::abs(T_ref / f.scene.reference_theory().T_tr - 1), 1e-4);
  EXPECT_GT(std::abs(a2_ref), 1e-4);
  for (const auto &[unknown, degree] :
       std::vector<std::pair<std::string, unsigned int>>{{"profile-ratio", 2},
                                                         {"density", 3}})
  {
    const Diagnostics d =
        stationary(spheres(effects, mesh(degree, unknown, 1, 8) + physics));
    EXPECT_NEAR(d.mass, 1.0, 1e-10) << unknown;
    EXPECT_NEAR(d.T_tr / T_ref, 1.0, 1e-5) << unknown;
    EXPECT_NEAR(d.a2, a2_ref, 1e-3 * std::abs(a2_ref) + 1e-6) << unknown;
    std::cout << unknown << ": T_tr " << d.T_tr << " (zero flux " << T_ref << "), a2 "
              << d.a2 << " (" << a2_ref << ")\n";
  }
}

TEST(ThreeDimensions, MemoryEstimateBoundsTheLuFill)
{
  const std::string effects = "  set Bath = true\n  set Gas model = langevin";
  for (const unsigned int degree : {2u, 3u})
  {
    const auto f =
        granbath::testing::make_scene(spheres(effects, mesh(degree, "density")));
    const FokkerPlanckProblem<3> problem(f.scene);
    // M - K: the pattern and the kind of matrix a time step factorises.
    dealii::SparseMatrix<double> matrix(
        problem.discrete_operator().sparse().get_sparsity_pattern());
    matrix.copy_from(problem.mass_matrix());
    matrix.add(-1.0, problem.discrete_operator().sparse());
    SparseLU lu;
    lu.initialize(matrix);
    const double estimate = problem.memory_estimate().factor_entries;
    const double measured = lu.factor_entries();
    std::cout << "degree " << degree << ": " << problem.n_dofs() << " dofs, LU "
              << measured << " entries, estimate " << estimate << "\n";
    EXPECT_GE(estimate, measured) << "degree " << degree;
    EXPECT_LT(estimate, 4 * measured) << "degree " << degree;
  }
}
