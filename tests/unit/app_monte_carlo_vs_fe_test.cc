// The FE-side post-processing of Task = compare (solver/correlation.h), on the
// paper's setting (alpha = 0.8, phi = 0.00785, bath on); the Monte Carlo
// against the FE solver at M = 100 (31 s) is in app_fe_vs_monte_carlo_slow_test.cc.
//
// - The Langevin (Ornstein-Uhlenbeck) operator has C(t) = (T_tr/M) e^{-Gamma t/M}
//   exactly, hence -C'(0)/C(0) = Gamma/M and D_tr = T_tr/Gamma: the FE values
//   must reproduce them to round-off (the Gaussian-ratio unknown makes the
//   discrete stationary state exact), at M = 100 and M = 2.
// - Kramers-Moyal (not an OU operator, no closed form): the Krylov C(t) must
//   match an independent ARKODE integration of M y' = K y, and D_tr from the
//   zero-mass Poisson solve must match the integral of that C(t).
// - The histogram-bin probabilities of the Langevin FE state are those of the
//   exact Gaussian (products of erf differences), in 3D those of its
//   (V_x, V_y) marginal.
#include <solver/correlation.h>
#include <solver/effect_registry.h>
#include <solver/fokker_planck.h>
#include <tests/support/unit_scenes.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <utility>
#include <vector>

using namespace granbath;
using granbath::testing::make_scene;
using granbath::testing::paper_compare_scene;

namespace
{
  std::vector<double>
  lags(const Scene &scene, const double step, const double end)
  {
    const double        tau = scene.reference_theory().relaxation_time();
    std::vector<double> t;
    for (double s = step; s <= end + 1e-12; s += step)
      t.push_back(s * tau);
    return t;
  }

  /// The largest difference of the bins \p p (fe_bin_probabilities' layout)
  /// from the 2D Gaussian of standard deviation \p sigma per axis (products
  /// of erf differences), and that Gaussian's probability inside the square.
  std::pair<double, double>
  gaussian_bins_error(const std::vector<double> &p,
                      const double               sigma,
                      const double               L,
                      const unsigned int         n)
  {
    const auto cdf = [&](const double x)
    { return 0.5 * std::erfc(-x / (sigma * std::sqrt(2.0))); };
    const double width = 2 * L / n;
    double       worst = 0, inside = 0;
    for (unsigned int i = 0; i < n; ++i)
      for (unsigned int j = 0; j < n; ++j)
      {
        const double px = cdf(-L + (i + 1) * width) - cdf(-L + i * width);
        const double py = cdf(-L + (j + 1) * width) - cdf(-L + j * width);
        worst           = std::max(worst, std::abs(p[i * n + j] - px * py));
        inside += px * py;
      }
    return {worst, inside};
  }
} // namespace

TEST(FeCorrelation, OrnsteinUhlenbeckIsExact)
{
  for (const double M : {100.0, 2.0})
  {
    auto                   f = make_scene(paper_compare_scene(M));
    FokkerPlanckProblem<2> problem(f.scene);
    const auto             h      = problem.stationary_solution();
    const auto             theory = f.scene.reference_theory();
    const auto             t      = lags(f.scene, 0.25, 8);
    const auto             c = fe_velocity_autocorrelation(problem, h, t, f.scene.time);
    EXPECT_NEAR(c.C0 / (theory.T_tr / M), 1.0, 1e-9) << "M = " << M;
    EXPECT_NEAR(c.initial_decay_rate / (theory.Gamma / M), 1.0, 1e-9) << "M = " << M;
    EXPECT_NEAR(c.D_tr / theory.D_tr, 1.0, 1e-9) << "M = " << M;
    ASSERT_EQ(c.C.size(), t.size() + 1);
    double worst = 0;
    for (std::size_t i = 0; i < c.t.size(); ++i)
      worst = std::max(
          worst, std::abs(c.C[i] - kernels::langevin_autocorrelation(theory, c.t[i])));
    EXPECT_LT(worst, 1e-9 * c.C0) << "M = " << M;
  }
}

TEST(FeCorrelation, KramersMoyalKrylovMatchesTimeIntegration)
{
  bool registered = false;
  for (const auto &e : effect_registry())
    registered =
        registered || (e.slot == EffectSlot::gas_model && e.name == "kramers-moyal");
  if (!registered)
    GTEST_SKIP() << "gas model kramers-moyal is not registered";

  auto f = make_scene(paper_compare_scene(100, "kramers-moyal"));
  f.scene.time.relative_tolerance = 1e-10;
  f.scene.time.absolute_tolerance = 1e-14;
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             h = problem.stationary_solution();
  const auto             t = lags(f.scene, 0.25, 8);
  const auto krylov        = fe_velocity_autocorrelation(problem, h, t, f.scene.time);
  const auto ode           = fe_velocity_autocorrelation(
      problem, h, t, f.scene.time, CorrelationMethod::time_integration);
  double worst = 0;
  for (std::size_t i = 0; i < t.size() + 1; ++i)
    worst = std::max(worst, std::abs(krylov.C[i] - ode.C[i]));
  std::cout << "Kramers-Moyal M = 100: max |C_krylov - C_ode| / C(0) = "
            << worst / krylov.C0 << ", Krylov error estimate "
            << krylov.C_error / krylov.C0 << "\n";
  EXPECT_LT(worst, 1e-7 * krylov.C0);
  EXPECT_LT(krylov.C_error, 1e-7 * krylov.C0);
  // Not the OU result: the exact coefficients shift the decay rate by -0.48%
  // at M = 100 (docs/monte_carlo.md), far beyond the solver's accuracy.
  const auto theory = f.scene.reference_theory();
  EXPECT_LT(krylov.initial_decay_rate / (theory.Gamma / 100.0), 0.999);

  // D_tr from the Poisson solve = int C dt (Simpson on a 1/16 grid to 30
  // relaxation times, where C has fallen by e^-30; Simpson's relative error for
  // e^-t on this grid is h^4/180 = 8.5e-8).
  const auto   tf       = lags(f.scene, 1.0 / 16, 30);
  const auto   long_c   = fe_velocity_autocorrelation(problem, h, tf, f.scene.time);
  const double step     = tf[0];
  double       integral = 0;
  for (std::size_t i = 0; i < long_c.C.size(); ++i)
  {
    const double w = (i == 0 || i + 1 == long_c.C.size()) ? 1 : (i % 2 ? 4 : 2);
    integral += w * long_c.C[i];
  }
  integral *= step / 3;
  ASSERT_EQ(long_c.C.size() % 2, 1u); // Simpson needs an even number of intervals
  std::cout << "D_tr: Poisson solve " << long_c.D_tr << ", int C dt " << integral
            << "\n";
  EXPECT_NEAR(integral / long_c.D_tr, 1.0, 1e-6);
}

TEST(FeCorrelation, BinProbabilitiesOfTheLangevinGaussian)
{
  auto                   f = make_scene(paper_compare_scene(100));
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             h      = problem.stationary_solution();
  const auto             theory = f.scene.reference_theory();
  const double           sigma  = std::sqrt(theory.T_tr / 100.0);
  const double           L = 5.5 * sigma; // bins not aligned with the cells on purpose
  const unsigned int     n = 23;
  const auto             p = fe_bin_probabilities(problem, h, L, n);
  ASSERT_EQ(p.size(), n * n + 1);
  const auto [worst, inside] = gaussian_bins_error(p, sigma, L, n);
  EXPECT_LT(worst, 1e-10);
  EXPECT_NEAR(p.back(), 1 - inside, 1e-10);
  // Point values: P(0) = 1/(2 pi sigma^2).
  const auto P0 = fe_density_values(problem, h, {Vec2{{0.0, 0.0}}});
  EXPECT_NEAR(P0[0] * 2 * M_PI * sigma * sigma, 1.0, 1e-9);
}

// In 3D the Monte Carlo's histogram is the (V_x, V_y) marginal: the bins
// and the plane values of the 3D Langevin FE state are those of the 2D
// Gaussian of the same T_tr (integrated over V_z), not of a slice.
TEST(FeCorrelation, BinsAndPlaneValuesOfThe3DLangevinGaussianAreItsMarginal)
{
  auto                   f = make_scene(paper_compare_scene(100) + R"(
subsection Physics
  set Dimension           = 3
  set Gas particle radius = 0.01
  set Intruder radius     = 0.01
  set Packing fraction    = 0.01
end
subsection Discretization
  set Element degree = 2
end
)");
  FokkerPlanckProblem<3> problem(f.scene);
  const auto             h      = problem.stationary_solution();
  const auto             theory = f.scene.reference_theory();
  const double           sigma  = std::sqrt(theory.T_tr / 100.0);
  const double           L      = 5.5 * sigma;
  const unsigned int     n      = 23;
  const auto             p      = fe_bin_probabilities(problem, h, L, n);
  ASSERT_EQ(p.size(), n * n + 1);
  const auto [worst, inside] = gaussian_bins_error(p, sigma, L, n);
  std::cout << "3D bins: largest error " << worst << "\n";
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(p.back(), 1 - inside, 1e-9);
  // The marginal at (0, 0) and (sigma, 0) is 1/(2 pi sigma^2) times 1 and
  // e^{-1/2}; the slice P(0, 0, 0) = (2 pi sigma^2)^{-3/2} differs by a
  // factor sqrt(2 pi) sigma.
  const auto P = fe_plane_marginal_values(
      problem, h, {Vec2{{0.0, 0.0}}, Vec2{{sigma, 0.0}}, Vec2{{0.0, 20 * sigma}}});
  EXPECT_NEAR(P[0] * 2 * M_PI * sigma * sigma, 1.0, 1e-8);
  EXPECT_NEAR(P[1] * 2 * M_PI * sigma * sigma, std::exp(-0.5), 1e-8);
  EXPECT_TRUE(std::isnan(P[2])); // outside the domain
}
