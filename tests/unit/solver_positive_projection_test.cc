// The initial condition's projection is non-negative (solver/positive_projection.h,
// docs/stability.md "A discontinuous start"). Expected values are the box's
// exact moments, T_tr = M a^2 / 3 for |vx|, |vy| < a, never a number the
// solver produced.
#include <solver/fokker_planck.h>
#include <tests/support/scene_builder.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_values.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace granbath;
using granbath::testing::make_scene;

namespace
{
  const double box_T_tr = 100 * 0.1 * 0.1 / 3; // M a^2 / 3

  std::string
  scene_text(const std::string &initial, const double cells_per_thermal_speed)
  {
    return R"(
set Task = evolve
subsection Physics
  set Intruder mass           = 100
  set Restitution coefficient = 0.8
  set Packing fraction        = 0.00785
end
subsection Effects
  set Gas model = langevin
end
subsection Output
  set Progress = false
end
subsection Mesh
  set Cells per thermal speed = )" +
           std::to_string(cells_per_thermal_speed) + R"(
end
subsection Initial condition
)" + initial +
           "end\n";
  }

  const std::string box = R"(
  set Type = function
  set Function expression = (abs(vx) < 0.1 && abs(vy) < 0.1) ? 1 : 0
)";

  /// min h / max h over 17 x 17 points of every cell, cell edges included:
  /// P = w h with w > 0, so this is min P's sign everywhere, not only at the
  /// diagnostics' quadrature points.
  double
  min_over_max_on_a_dense_grid(const FokkerPlanckProblem<2> &problem,
                               const dealii::Vector<double> &h)
  {
    const dealii::QIterated<2> points(dealii::QTrapezoid<1>(), 16);
    dealii::FEValues<2>        values(problem.get_fe(), points, dealii::update_values);
    std::vector<double>        h_q(points.size());
    double                     lo = 0, hi = 0;
    for (const auto &cell : problem.get_dof_handler().active_cell_iterators())
    {
      values.reinit(cell);
      values.get_function_values(h, h_q);
      for (const double v : h_q)
      {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    return lo / hi;
  }
} // namespace

// The box |vx|, |vy| < 0.1 at M = 100 spans 2.6 cells of the default mesh: its
// Q4 projection overshoots to min P = -4.5e-2 max P (Bernstein coefficients
// -0.94 of the largest). Limited, P >= 0 everywhere and the mass is exactly
// that of the projection (1); the density's own moments by the refined rule
// are the box's to the rule's 1/256-cell resolution of the edges.
TEST(PositiveProjection, BoxStartIsNonNegativeEverywhereWithItsMass)
{
  auto                   f = make_scene(scene_text(box, 1));
  FokkerPlanckProblem<2> problem(f.scene);
  const auto             h = problem.initial_condition();
  const auto            &r = problem.initial_projection_report();
  EXPECT_TRUE(r.limited);
  EXPECT_LT(r.min_P_over_max_P_before, -1e-2); // the overshoot the limiter removes
  EXPECT_GE(min_over_max_on_a_dense_grid(problem, h), 0.0);
  EXPECT_NEAR(problem.discrete_mass(h), 1.0, 1e-14);
  EXPECT_NEAR(r.T_tr_function / box_T_tr, 1.0, 5e-4);
  const auto d = problem.diagnostics(h, 0.0);
  EXPECT_GE(d.min_P, 0.0);
  EXPECT_NEAR(d.mean_velocity[0], 0.0, 1e-14);
  EXPECT_NEAR(d.mean_velocity[1], 0.0, 1e-14);
}

// The limiter smears the step over the cells it cuts, so the moments it moves
// go to zero with the cell width: T_tr(0) is 8.4% off the box's on 1 cell per
// thermal speed and 0.4% on 4 (docs/stability.md). Without the refined rule
// for the right-hand side the unlimited projection alone was 11% off.
TEST(PositiveProjection, BoxMomentsConvergeWithTheMesh)
{
  std::vector<double> errors;
  for (const double cells : {1.0, 4.0})
  {
    auto                   f = make_scene(scene_text(box, cells));
    FokkerPlanckProblem<2> problem(f.scene);
    const auto             h = problem.initial_condition();
    EXPECT_TRUE(problem.initial_projection_report().limited);
    EXPECT_GE(min_over_max_on_a_dense_grid(problem, h), 0.0);
    errors.push_back(std::abs(problem.diagnostics(h, 0.0).T_tr / box_T_tr - 1));
  }
  EXPECT_GT(errors[0], 2e-2); // the coarse mesh does not resolve the box
  EXPECT_LT(errors[1], 5e-3);
  EXPECT_LT(errors[1], errors[0] / 10);
}

// A resolved smooth start is left alone: the limiter does not act, and the
// projection keeps the density's T_tr to the discretisation's accuracy.
TEST(PositiveProjection, ResolvedSmoothStartIsNotLimited)
{
  for (const std::string &initial :
       {std::string("  set Type = gaussian\n  set Temperature = 0.3\n"),
        std::string("  set Type = function\n"
                    "  set Function expression = exp(-(vx^2 + vy^2) / (2 * 0.003))\n")})
  {
    auto                   f = make_scene(scene_text(initial, 1));
    FokkerPlanckProblem<2> problem(f.scene);
    const auto             h = problem.initial_condition();
    const auto            &r = problem.initial_projection_report();
    EXPECT_FALSE(r.limited) << initial;
    EXPECT_GE(r.min_P_over_max_P_before, -1e-12) << initial;
    EXPECT_NEAR(problem.diagnostics(h, 0.0).T_tr / r.T_tr_function, 1.0, 1e-8)
        << initial;
    EXPECT_NEAR(r.T_tr_function / 0.3, 1.0, 1e-6) << initial;
  }
}
