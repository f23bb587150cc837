// Convergence of the FE solution of the Ornstein-Uhlenbeck transient (bath +
// Langevin gas, M = 100): a Gaussian start stays Gaussian with mean
// mu + (mu0 - mu) e^{-t} and variance 1 + (s0^2 - 1) e^{-2t} (scaled units),
// the exact solution. For continuous Q_p elements the L2 error must converge
// at order p + 1 under uniform refinement (Ciarlet; step-7). We measure the
// error at t = 0.5 and t = 1 relaxation times with tight time tolerances (so
// the time error is far below the space error) and check the observed order.
#include <solver/fokker_planck.h>
#include <solver/time_integrator.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace granbath;

namespace
{
  std::vector<double>
  errors_at(const unsigned int degree,
            const double       cells_per_thermal_speed,
            const std::string &unknown)
  {
    // The Gaussian ratio h = P/G suits starts no hotter than the stationary
    // state (h then stays bounded); the density unknown takes the hot start.
    const std::string temperature = unknown == "density" ? "0.8" : "0.3";
    auto f = granbath::testing::make_scene(R"(
subsection Physics
  set Intruder mass = 100
end
subsection Initial condition
  set Temperature   = )" + temperature + R"(
  set Mean velocity = 0.04, 0.02
end
subsection Mesh
  set Domain half width = 7
  set Core half width   = 7
end
subsection Time stepping
  set Relative tolerance = 1e-11
  set Absolute tolerance = 1e-14
end
subsection Discretization
  set Element degree = )" + std::to_string(degree) +
                                           R"(
  set Unknown = )" + unknown + R"(
end
subsection Mesh
  set Cells per thermal speed = )" + std::to_string(cells_per_thermal_speed) +
                                           R"(
end
)");
    FokkerPlanckProblem<2> problem(f.scene);
    auto                   h = problem.initial_condition();
    std::vector<double>    e;
    integrate_linear_system(problem.mass_matrix(),
                            problem.discrete_operator(),
                            problem.time_settings(f.scene.time),
                            problem.dof_weights(),
                            0.0,
                            {0.5, 1.0},
                            h,
                            [&](double                        t,
                                const dealii::Vector<double> &y,
                                const TimeIntegrationStatistics &)
                            {
                              if (t > 0)
                                e.push_back(problem.diagnostics(y, t).L2_exact);
                            });
    return e;
  }

  void
  check_order(const unsigned int         degree,
              const std::vector<double> &levels,
              const std::string         &unknown)
  {
    std::vector<std::vector<double>> e;
    for (const double c : levels)
      e.push_back(errors_at(degree, c, unknown));
    for (std::size_t k = 1; k < levels.size(); ++k)
      for (std::size_t j = 0; j < 2; ++j)
      {
        const double order =
            std::log(e[k - 1][j] / e[k][j]) / std::log(levels[k] / levels[k - 1]);
        std::cout << "Q" << degree << " " << unknown << " cells/speed " << levels[k]
                  << " t=" << 0.5 * (j + 1) << ": L2 error " << e[k][j] << ", order "
                  << order << "\n";
        // Theoretical order p + 1; allow 0.3 for pre-asymptotic effects.
        EXPECT_GT(order, degree + 1 - 0.3);
        EXPECT_LT(order, degree + 1 + 0.7); // far above would mean a broken reference
      }
  }
} // namespace

TEST(OrnsteinUhlenbeckConvergence, Q1Density)
{
  check_order(1, {2, 4, 8}, "density");
}

TEST(OrnsteinUhlenbeckConvergence, Q2Density)
{
  check_order(2, {1, 2, 4}, "density");
}

TEST(OrnsteinUhlenbeckConvergence, Q2GaussianRatio)
{
  check_order(2, {1, 2, 4}, "gaussian-ratio");
}
