// The discretisation error estimates (solver/accuracy.h, docs/accuracy.md) against
// the exact answers of the Ornstein-Uhlenbeck models (bath + Langevin gas):
//  - stationary: the Gaussian at the Langevin T_tr and mean velocity, a2 = 0
//    (docs/physics.md), solved for the density unknown (the Gaussian ratio
//    makes the discrete stationary state exact, no error to estimate);
//  - a transient from a hot, off-centre Gaussian: it stays Gaussian with
//    mean mu + (mu0 - mu) e^{-t} and variance 1 + (s0^2 - 1) e^{-2t} (scaled).
// Over a ladder of resolutions (space: cells per thermal speed; time: the
// ARKODE tolerances) the estimate must bound the true error and be at most
// 30 times larger: an estimate 0 or 1000 times too large fails.
#include <solver/accuracy.h>
#include <solver/fokker_planck.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>

using namespace granbath;

namespace
{
  constexpr double max_efficiency = 30;

  struct Exact
  {
    double T_tr;
    double a2 = 0;
    Vec2   mean;
  };

  /// The true errors of \p d against \p exact (P: the diagnostics' L1
  /// distance to the exact Gaussian, \p l1).
  QuantityErrors
  true_errors(const Diagnostics &d, const Exact &exact, const double l1)
  {
    return {std::abs(d.T_tr - exact.T_tr),
            std::abs(d.a2 - exact.a2),
            std::hypot(d.mean_velocity[0] - exact.mean[0],
                       d.mean_velocity[1] - exact.mean[1]),
            l1};
  }

  void
  expect_bounds(const QuantityErrors &estimate,
                const QuantityErrors &truth,
                const std::string    &rung,
                const bool            check_a2,
                const bool            check_mean)
  {
    const auto check = [&](const char *name, const double e, const double t)
    {
      SCOPED_TRACE(rung + ", " + name);
      EXPECT_GE(e, t) << "estimate " << e << " below the true error " << t;
      EXPECT_LE(e, max_efficiency * t)
          << "estimate " << e << " more than 30x the true error " << t;
    };
    check("T_tr", estimate.T_tr, truth.T_tr);
    if (check_a2)
      check("a2", estimate.a2, truth.a2);
    if (check_mean)
      check("mean velocity", estimate.mean_velocity, truth.mean_velocity);
    check("P (L1)", estimate.P_L1, truth.P_L1);
  }

  std::string
  scene_text(const std::string &task,
             const double       cells,
             const unsigned int degree,
             const double       rtol,
             const std::string &unknown)
  {
    std::ostringstream s;
    s << "set Task = " << task << R"(
subsection Physics
  set Intruder mass = 100
end
subsection Initial condition
  set Temperature   = 0.3
  set Mean velocity = 0.04, 0.02
end
subsection Discretization
  set Element degree = )"
      << degree << "\n  set Unknown = " << unknown << R"(
end
subsection Mesh
  set Cells per thermal speed = )"
      << cells << R"(
end
subsection Time stepping
  set End time        = 1
  set Output interval = 0
  set Relative tolerance = )"
      << rtol << "\n  set Absolute tolerance = " << rtol * 1e-3 << "\nend\n";
    return s.str();
  }

  /// The exact Ornstein-Uhlenbeck state at \p t relaxation times from the
  /// scene's initial Gaussian (t = infinity: the stationary state).
  Exact
  exact_state(const Scene &scene, const double t)
  {
    const auto   theory = scene.reference_theory();
    const double decay  = std::isinf(t) ? 0.0 : std::exp(-t);
    Exact        e;
    e.T_tr = theory.T_tr + (scene.initial.temperature - theory.T_tr) * decay * decay;
    for (unsigned int i = 0; i < 2; ++i)
      e.mean[i] = theory.mean_velocity[i] +
                  (scene.initial.mean[i] - theory.mean_velocity[i]) * decay;
    return e;
  }

  struct Run
  {
    /// On the heap: the problem keeps a reference to the scene.
    std::unique_ptr<granbath::testing::SceneFixture> f;
    std::unique_ptr<FokkerPlanckProblem<2>>          problem;
    dealii::Vector<double>                           h;
    Diagnostics                                      d;
  };

  Run
  solve(const std::string &text, const bool stationary)
  {
    Run r;
    r.f = std::make_unique<granbath::testing::SceneFixture>(
        granbath::testing::make_scene(text));
    r.problem = std::make_unique<FokkerPlanckProblem<2>>(r.f->scene);
    r.h       = final_state(*r.problem, r.f->scene.time, stationary, {1.0});
    r.d       = r.problem->diagnostics(r.h, stationary ? 0.0 : 1.0);
    return r;
  }
} // namespace

// Stationary state of bath + Langevin gas (M = 100): exact Gaussian at the
// Langevin T_tr, a2 = 0. The density unknown (the Gaussian ratio is exact).
// The mesh is centred on the mean, so <V> is exact to round-off: its
// estimate must then be at round-off too.
TEST(ErrorEstimate, StationaryOrnsteinUhlenbeckSpace)
{
  for (const double cells : {1.0, 2.0, 4.0})
  {
    const auto r     = solve(scene_text("stationary", cells, 2, 1e-7, "density"), true);
    const auto exact = exact_state(r.f->scene, HUGE_VAL);
    const auto estimate =
        estimate_errors(r.f->scene, *r.problem, r.h, r.d, true, {}, {true, true});
    EXPECT_FALSE(estimate.time.estimated);
    const auto truth = true_errors(r.d, exact, r.d.L1_stationary);
    std::printf("stationary Q2, %g cells per thermal speed: T_tr %.2e / %.2e, a2 "
                "%.2e / %.2e, P %.2e / %.2e (estimate / true), cost %.3f s\n",
                cells,
                estimate.total().T_tr,
                truth.T_tr,
                estimate.total().a2,
                truth.a2,
                estimate.total().P_L1,
                truth.P_L1,
                estimate.cost_s());
    expect_bounds(estimate.total(),
                  truth,
                  "cells per thermal speed " + std::to_string(cells),
                  true,
                  false);
    EXPECT_LT(truth.mean_velocity, 1e-15);
    EXPECT_LT(estimate.total().mean_velocity, 1e-15);
  }
}

// The transient from a cold, off-centre Gaussian (T_0 = 0.3, <V>_0 = (0.04,
// 0.02)) at t = 1 relaxation time, with tolerances tight enough that the time
// error is far below the space error: the space estimate against the exact
// Gaussian, over a ladder of meshes.
TEST(ErrorEstimate, TransientOrnsteinUhlenbeckSpace)
{
  for (const double cells : {0.75, 1.0, 1.5})
  {
    const auto r = solve(scene_text("evolve", cells, 1, 1e-8, "gaussian-ratio"), false);
    const auto exact = exact_state(r.f->scene, 1.0);
    const auto estimate =
        estimate_errors(r.f->scene, *r.problem, r.h, r.d, false, {1.0}, {true, false});
    const auto truth = true_errors(r.d, exact, r.d.L1_exact);
    std::printf("transient Q1, %g cells per thermal speed: T_tr %.2e / %.2e, a2 "
                "%.2e / %.2e, <V> %.2e / %.2e, P %.2e / %.2e, cost %.3f s\n",
                cells,
                estimate.space.error.T_tr,
                truth.T_tr,
                estimate.space.error.a2,
                truth.a2,
                estimate.space.error.mean_velocity,
                truth.mean_velocity,
                estimate.space.error.P_L1,
                truth.P_L1,
                estimate.cost_s());
    expect_bounds(estimate.space.error,
                  truth,
                  "cells per thermal speed " + std::to_string(cells),
                  true,
                  true);
  }
}

// The same transient over a ladder of ARKODE tolerances: the time estimate
// against the time error, the distance to the same mesh integrated at
// relative tolerance 1e-12 (the exact solution of the semi-discrete system,
// to far below these errors).
TEST(ErrorEstimate, TransientOrnsteinUhlenbeckTime)
{
  const auto reference =
      solve(scene_text("evolve", 1, 2, 1e-12, "gaussian-ratio"), false);
  for (const double rtol : {1e-4, 1e-5, 1e-6})
  {
    const auto r = solve(scene_text("evolve", 1, 2, rtol, "gaussian-ratio"), false);
    const auto estimate =
        estimate_errors(r.f->scene, *r.problem, r.h, r.d, false, {1.0}, {false, true});
    Exact      semi_discrete{reference.d.T_tr,
                        reference.d.a2,
                        {{reference.d.mean_velocity[0], reference.d.mean_velocity[1]}}};
    const auto truth =
        true_errors(r.d,
                    semi_discrete,
                    l1_distance(*r.problem, r.h, *reference.problem, reference.h));
    std::printf("transient Q2, rtol %g: T_tr %.2e / %.2e, a2 %.2e / %.2e, <V> "
                "%.2e / %.2e, P %.2e / %.2e, cost %.3f s\n",
                rtol,
                estimate.time.error.T_tr,
                truth.T_tr,
                estimate.time.error.a2,
                truth.a2,
                estimate.time.error.mean_velocity,
                truth.mean_velocity,
                estimate.time.error.P_L1,
                truth.P_L1,
                estimate.cost_s());
    expect_bounds(
        estimate.time.error, truth, "rtol " + std::to_string(rtol), true, true);
  }
}
