// The full linear Boltzmann operator (Gas model = boltzmann):
// exact facts of the master equation (docs/physics.md) it must reproduce.
//  - Mass conservation by the discrete operator itself: 1^T K = 0 (the column
//    sums of gain and loss cancel) for any P, to round-off.
//  - alpha = 1: the stationary state is the Maxwellian at T_b for any M, with
//    and without the bath; the Gaussian-ratio unknown holds it exactly in the
//    FE space (h = 1), so what is left is the quadrature of the operator.
//  - No bath: the Maxwellian at T* = (1+alpha) M T_g/(2M + (1-alpha) m).
// On a finite domain the jumps that would leave it are dropped from gain and
// loss alike, so detailed balance W(V'->V) G(V') = W(V->V') G(V) makes the
// Maxwellian restricted to the domain the exact stationary state of the
// truncated problem (and the bath's zero-flux boundary holds it too): the
// tests compare with its moments (truncated_maxwellian below), so what they
// measure is the operator's quadrature, to 1e-8 in T_tr and 1e-7 in a2.
// Small meshes (Q3, 6 thermal speeds) keep each case at 16 to 120 s; the
// accuracy on the default mesh is in docs/effect_boltzmann.md.
//  - Its temperature mode: the Gaussian closure's rate, not the Langevin
//    limit's (RelaxationSpectrum.Boltzmann*, 50 and 70 s; the
//    Ornstein-Uhlenbeck spectrum is in solver_spectrum_test.cc).
// Label slow: scripts/test.sh --all and CI run these.
#include <kernels/gas.h>
#include <kernels/gaussian_closure.h>
#include <kernels/langevin.h>
#include <solver/fokker_planck.h>
#include <solver/spectrum.h>
#include <solver/time_integrator.h>
#include <tests/support/truncated_maxwellian.h>
#include <tests/support/unit_scenes.h>

#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <vector>

using namespace granbath;

namespace
{
  /// The no-bath exact state of a scene: T* = (1+alpha) M T_g/(2M + (1-alpha) m)
  /// and the truncated Maxwellian's (T_tr/T* - 1, a2) on the problem's domain.
  struct NoBathExact
  {
    double                    T_star;
    std::pair<double, double> truncated;
  };

  NoBathExact
  no_bath_exact(const granbath::testing::SceneFixture &f,
                const FokkerPlanckProblem<2>          &problem,
                const double                           M,
                const double                           alpha)
  {
    const double T_g    = f.scene.gas_state().T_g;
    const double T_star = (1 + alpha) * M * T_g / (2 * M + (1 - alpha) * 1.0);
    return {T_star,
            granbath::testing::truncated_maxwellian(
                problem.domain_half_width() * std::sqrt(problem.units().T_ref / T_star),
                2)};
  }

  granbath::testing::SceneFixture
  boltzmann_scene(const double       M,
                  const double       alpha,
                  const bool         bath,
                  const std::string &unknown,
                  const double       cells_per_thermal_speed = 1,
                  const std::string &gas_model               = "boltzmann")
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
  set Gas model = )" + gas_model + R"(
end
subsection Mesh
  set Number of thermal speeds = 6
  set Cells per thermal speed = )" + std::to_string(cells_per_thermal_speed) +
                                         R"(
end
subsection Discretization
  set Element degree = 3
  set Unknown = )" + unknown + R"(
end
)");
  }
  /// alpha = 1 with the bath at M, Q3, 6 thermal speeds, 1 cell per thermal
  /// speed: the stationary T_tr/T_b - 1 and a2 minus those of the truncated
  /// Maxwellian (exactly 0 for the operator without quadrature error).
  struct MaxwellianErrors
  {
    double T_tr, a2;
  };
  MaxwellianErrors
  elastic_maxwellian_errors(const double M)
  {
    const auto             f = boltzmann_scene(M, 1.0, true, "gaussian-ratio");
    FokkerPlanckProblem<2> problem(f.scene);
    const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
    const auto             exact = granbath::testing::truncated_maxwellian(
        problem.domain_half_width() * std::sqrt(problem.units().T_ref / 1.0), 2);
    std::cout << "alpha = 1, M = " << M << ": T_tr/T_b - 1 = " << d.T_tr - 1
              << " (truncated " << exact.first << "), a2 = " << d.a2 << " ("
              << exact.second << "), " << problem.n_dofs() << " dofs, assembly "
              << problem.assembly_time_s() << " s\n";
    return {d.T_tr - 1 - exact.first, d.a2 - exact.second};
  }
} // namespace

TEST(Boltzmann, DiscreteOperatorConservesMass)
{
  for (const double M : {2.0, 100.0})
  {
    const auto             f = boltzmann_scene(M, 0.8, true, "density");
    FokkerPlanckProblem<2> problem(f.scene);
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
    const auto             f = boltzmann_scene(5, 1.0, bath, "gaussian-ratio");
    FokkerPlanckProblem<2> problem(f.scene);
    const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
    const double           T_b   = 1.0;
    const auto             exact = granbath::testing::truncated_maxwellian(
        problem.domain_half_width() * std::sqrt(problem.units().T_ref / T_b), 2);
    std::cout << "alpha = 1, M = 5, bath " << bath << ": T_tr/T_b - 1 = " << d.T_tr - 1
              << " (truncated Maxwellian " << exact.first << "), a2 = " << d.a2 << " ("
              << exact.second << ")\n";
    EXPECT_NEAR(d.T_tr / T_b - 1, exact.first, 1e-8);
    EXPECT_NEAR(d.a2, exact.second, 1e-7);
    EXPECT_NEAR(d.mass, 1.0, 1e-12);
  }
}

// Large M: where the kernel's reach covers half a cell or more but its width
// k sigma is a fraction of the cell (M = 300 at one cell per thermal speed:
// width 0.12 thermal speeds, reach 0.8), g varies on that width across the
// whole source cell, and the outer rule must resolve it
// (docs/effect_boltzmann.md, "The outer rule"). With the plain Gauss rule of
// degree + 2 points a2 was 2.3e-4 (exact 0) and T_tr 3.7e-7 off.
TEST(Boltzmann, ElasticGasMaxwellianWhereTheReachSpansTheCell)
{
  const auto e = elastic_maxwellian_errors(300);
  EXPECT_NEAR(e.T_tr, 0.0, 1e-8);
  EXPECT_NEAR(e.a2, 0.0, 1e-7);
}

// The kernel's reach: jumps longer than k(|V - u| + n sigma) are left out of
// both gain and loss (the mass stays exact), and they carry e^{-n^2/2} of the
// rate but about n^2 e^{-n^2/2} of the energy exchange. At n = 7 that left a
// floor of -5.1e-10 in T_tr that neither the degree nor the outer or inner
// rule moved (docs/effect_boltzmann.md, "The reach"); n = 8 leaves 2e-12 here.
TEST(Boltzmann, ElasticGasMaxwellianToTheReachTail)
{
  EXPECT_NEAR(elastic_maxwellian_errors(100).T_tr, 0.0, 1e-10);
}

TEST(Boltzmann, WithoutBathTheEffectiveMassMaxwellian)
{
  const double           M = 2, alpha = 0.8;
  const auto             f = boltzmann_scene(M, alpha, false, "gaussian-ratio");
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
  const auto             exact  = no_bath_exact(f, problem, M, alpha);
  const double           T_star = exact.T_star, T_g = f.scene.gas_state().T_g;
  std::cout << "no bath, M = 2, alpha = 0.8, gaussian-ratio: T_tr/T* - 1 = "
            << d.T_tr / T_star - 1 << " (truncated " << exact.truncated.first
            << "), a2 = " << d.a2 << " (" << exact.truncated.second
            << "), Langevin T_g' = " << (1 + alpha) * T_g / 2 << "\n";
  EXPECT_NEAR(d.T_tr / T_star - 1, exact.truncated.first, 1e-8);
  EXPECT_NEAR(d.a2, exact.truncated.second, 1e-7);
  // Not the Langevin answer (T_g' = (1+alpha) T_g/2): 5% away at M = 2.
  EXPECT_GT(std::abs(d.T_tr / ((1 + alpha) * T_g / 2) - 1), 0.02);
}

// The density unknown holds the Maxwellian only up to the FE interpolation:
// its error converges under refinement at least at the order of Q3's L2
// error, h^4 (measured 5.4 and 6.1 here, 7.6-9.0 at M = 1, 2:
// docs/effect_boltzmann.md), to T_tr 1e-8 and a2 1e-7 at 2 cells per thermal
// speed. M = 5, where the kernel is wider than the cells: at M = 100 the
// orders this test measured (6.7, 9.0) were those of the outer rule's error
// on the coarser mesh (docs/effect_boltzmann.md, "The outer rule"), and at
// M = 25 and 100 the two meshes now sit at 0.9e-9 to 6.5e-9 in T_tr (order
// about 2; the reach of 8 sigma took M = 5's 2-cell error to 1.5e-11).
TEST(Boltzmann, DensityUnknownConvergesToTheNoBathMaxwellian)
{
  const double        M = 5, alpha = 0.8;
  std::vector<double> T_error, a2_error;
  for (const double cells : {1.0, 2.0})
  {
    const auto             f = boltzmann_scene(M, alpha, false, "density", cells);
    FokkerPlanckProblem<2> problem(f.scene);
    const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
    const auto             exact = no_bath_exact(f, problem, M, alpha);
    T_error.push_back(std::abs(d.T_tr / exact.T_star - 1 - exact.truncated.first));
    a2_error.push_back(std::abs(d.a2 - exact.truncated.second));
    std::cout << cells << " cells per thermal speed, " << problem.n_dofs()
              << " dofs: T_tr error " << T_error.back() << ", a2 error "
              << a2_error.back() << ", assembly " << problem.assembly_time_s()
              << " s\n";
  }
  std::cout << "observed orders: T_tr " << std::log2(T_error[0] / T_error[1]) << ", a2 "
            << std::log2(a2_error[0] / a2_error[1]) << "\n";
  EXPECT_GT(std::log2(T_error[0] / T_error[1]), 4.0);
  EXPECT_GT(std::log2(a2_error[0] / a2_error[1]), 4.0);
  EXPECT_LT(T_error[1], 1e-8);
  EXPECT_LT(a2_error[1], 1e-7);
}

// Large M: the full operator and the second-order truncation carry the same
// first and second jump moments, so their stationary temperatures differ at
// O(eps^4) = (m/M)^2 (docs/effect_boltzmann.md, "Large M: against
// kramers-moyal": 0.34-0.83 eps^4 at M = 1000 on the default mesh). A
// boltzmann D2 off at O(eps^2) would move T_tr by about eps^2 = 1e-3, 1000
// times the bound. On the small mesh of these tests (Q3, 6 thermal speeds,
// 1 cell per thermal speed; each operator on its own 'auto' unknown).
TEST(Boltzmann, AgreesWithKramersMoyalToEps4AtLargeM)
{
  const double           M = 1000, eps4 = 1.0 / (M * M);
  const auto             boltzmann = boltzmann_scene(M, 0.8, true, "auto");
  const auto             km = boltzmann_scene(M, 0.8, true, "auto", 1, "kramers-moyal");
  FokkerPlanckProblem<2> b(boltzmann.scene), k(km.scene);
  const auto             db         = b.diagnostics(b.stationary_solution(), 0.0);
  const auto             dk         = k.diagnostics(k.stationary_solution(), 0.0);
  const double           difference = db.T_tr / dk.T_tr - 1;
  std::cout << "M = 1000: boltzmann T_tr " << std::setprecision(10) << db.T_tr
            << ", kramers-moyal " << dk.T_tr << ", relative difference " << difference
            << " = " << difference / eps4 << " eps^4 (assembly " << b.assembly_time_s()
            << " s, " << b.n_dofs() << " dofs)\n";
  EXPECT_LT(std::abs(difference), 2 * eps4);
  EXPECT_NEAR(db.mass, 1.0, 1e-12);
}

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
  auto f = granbath::testing::boltzmann_M2_scene(R"(set Task = evolve
subsection Initial condition
  set Type        = gaussian
  set Temperature = 2
end
subsection Output
  set Progress = false
end
)");
  FokkerPlanckProblem<2> problem(f.scene);
  std::vector<double>    T;
  auto                   h = problem.initial_condition();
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
    auto                   f = granbath::testing::make_scene(R"(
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
    FokkerPlanckProblem<2> problem(f.scene);
    const auto            &p   = f.scene.physics;
    const auto             gas = kernels::gas_state(p);
    const double           closure =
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
