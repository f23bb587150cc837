// solve_scene (solver/scene_solve.h), the FE layer's one entry point, used as
// a task uses it, against the exact answers of the Ornstein-Uhlenbeck model
// (bath + Langevin gas, M = 100: a Gaussian start stays Gaussian, with
// variance 1 + (s0^2 - 1) e^{-2t} in scaled units, docs/physics.md):
//  - a target accuracy climbs the resolution ladder until the estimate meets
//    the target, and the true error of T_tr is below the estimate;
//  - an evolve reports every output time to the observer, conserves the mass
//    to round-off, and a solve resumed from the state at an output time ends
//    bitwise where the uninterrupted one ends, on one mesh and on stage
//    meshes (the integrator restarts at output times);
//  - an error estimate whose second solve fails leaves the answer as it is.
#include <kernels/interrupt.h>
#include <solver/scene_solve.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

using namespace granbath;

namespace
{
  /// The output times an evolve showed, and its state at one of them.
  class Recorder : public SolveObserver<2>
  {
  public:
    explicit Recorder(const double keep_at_ = -1) : keep_at(keep_at_)
    {
    }
    std::vector<double>           times;
    std::optional<EvolutionState> kept;
    unsigned int                  levels = 0;

    void
    level_started(unsigned int) override
    {
      ++levels;
      times.clear();
    }
    void
    output_time(const FokkerPlanckProblem<2> &,
                const EvolutionState &state,
                const Diagnostics &) override
    {
      times.push_back(state.t);
      if (state.t == keep_at)
        kept = state;
    }

  private:
    double keep_at;
  };

  std::unique_ptr<granbath::testing::SceneFixture>
  scene(const std::string &text)
  {
    return std::make_unique<granbath::testing::SceneFixture>(
        granbath::testing::make_scene(text));
  }

  std::string
  evolve_text(const double temperature, const std::string &adapt)
  {
    std::ostringstream s;
    s << R"(set Task = evolve
subsection Physics
  set Intruder mass = 100
end
subsection Initial condition
  set Temperature   = )"
      << temperature << R"(
  set Mean velocity = 0.04, 0.02
end
subsection Discretization
  set Element degree = 3
end
subsection Mesh
  set Adapt in time = )"
      << adapt << R"(
end
subsection Time stepping
  set End time        = 1
  set Output interval = 0.25
  set Relative tolerance = 1e-8
  set Absolute tolerance = 1e-11
end
subsection Accuracy
  set Error estimate = on
end
)";
    return s.str();
  }

  /// Bath + Langevin gas at M = 100, stationary, Q2 on the density unknown
  /// (the Gaussian ratio would be exact at once), with \p accuracy's lines
  /// in subsection Accuracy.
  std::string
  stationary_text(const std::string &accuracy)
  {
    return R"(set Task = stationary
subsection Physics
  set Intruder mass = 100
end
subsection Discretization
  set Element degree = 2
  set Unknown = density
end
subsection Accuracy
)" + accuracy +
           "end\n";
  }

  /// The exact T_tr at scaled time \p t from the scene's Gaussian start.
  double
  exact_T_tr(const Scene &scene, const double t)
  {
    const double T = scene.reference_theory().T_tr, decay = std::exp(-2 * t);
    return T + (scene.initial.temperature - T) * decay;
  }
} // namespace

// Stationary, density unknown (the Gaussian ratio would be exact at once),
// from a coarse mesh: the ladder refines until the estimate of T_tr's
// relative error is below 1e-9, and the true error is below the estimate.
TEST(SolveScene, StationaryTargetAccuracyClimbsTheLadder)
{
  const auto f        = scene(stationary_text("  set Target relative error = 1e-9\n"));
  const auto accuracy = AccuracySettings::parse_parameters(f->scene.parameters);
  ASSERT_TRUE(accuracy.targeted());
  Recorder   observer;
  const auto s =
      solve_scene(f->scene, SolveKind::stationary, accuracy, nullptr, observer);
  ASSERT_TRUE(s.estimate);
  const double T     = f->scene.reference_theory().T_tr;
  const double truth = std::abs(s.last.T_tr - T) / T;
  std::printf("%zu levels, final degree %u, %g cells per thermal speed: relative "
              "T_tr error %.2e, estimate %.2e\n",
              s.levels.size(),
              s.settings.degree,
              s.settings.mesh.cells_per_thermal_speed,
              truth,
              s.levels.back().relative.T_tr);
  EXPECT_GE(s.levels.size(), 2u);
  EXPECT_EQ(observer.levels, s.levels.size());
  EXPECT_LE(s.levels.back().relative.T_tr, 1e-9);
  EXPECT_LE(truth, s.levels.back().relative.T_tr);
  // The first level's estimate was above the target: the climb was needed.
  EXPECT_GT(s.levels.front().relative.T_tr, 1e-9);
}

// One mesh: every output time reaches the observer; the mass is conserved
// to round-off; the estimate bounds the true error; a resume at t = 0.5
// ends bitwise where the whole run ends.
TEST(SolveScene, EvolveOnOneMeshResumesBitwise)
{
  const auto f        = scene(evolve_text(0.3, "false"));
  const auto accuracy = AccuracySettings::parse_parameters(f->scene.parameters);
  Recorder   whole(0.5);
  const auto s = solve_scene(f->scene, SolveKind::evolve, accuracy, nullptr, whole);
  ASSERT_FALSE(s.staged);
  EXPECT_EQ(whole.times, (std::vector<double>{0, 0.25, 0.5, 0.75, 1}));
  EXPECT_LT(s.evolution.max_mass_drift, 1e-12);
  ASSERT_TRUE(s.estimate);
  const double truth = std::abs(s.last.T_tr - exact_T_tr(f->scene, 1.0));
  std::printf("T_tr error %.2e, estimate %.2e\n", truth, s.estimate->total().T_tr);
  EXPECT_LE(truth, s.estimate->total().T_tr);
  ASSERT_TRUE(whole.kept);

  Recorder   rest;
  const auto resumed =
      solve_scene(f->scene, SolveKind::evolve, accuracy, &*whole.kept, rest);
  EXPECT_EQ(rest.times, (std::vector<double>{0.75, 1}));
  EXPECT_EQ(resumed.last.T_tr, s.last.T_tr);
  EXPECT_EQ(resumed.last.a2, s.last.a2);
  EXPECT_EQ(resumed.evolution.stats.n_steps, s.evolution.stats.n_steps);
}

// Stage meshes (a hot start, Adapt in time = true): the same, with the
// stages carried through the resume.
TEST(SolveScene, EvolveInStagesResumesBitwise)
{
  const auto f        = scene(evolve_text(30, "true"));
  const auto accuracy = AccuracySettings::parse_parameters(f->scene.parameters);
  Recorder   whole(0.5);
  const auto s = solve_scene(f->scene, SolveKind::evolve, accuracy, nullptr, whole);
  ASSERT_TRUE(s.staged);
  std::printf("%zu stages, T_tr %.10g (exact %.10g)\n",
              s.stages.size(),
              s.last.T_tr,
              exact_T_tr(f->scene, 1.0));
  EXPECT_GE(s.stages.size(), 2u);
  EXPECT_EQ(whole.times, (std::vector<double>{0, 0.25, 0.5, 0.75, 1}));
  EXPECT_LT(std::abs(s.last.T_tr - exact_T_tr(f->scene, 1.0)) / s.last.T_tr, 1e-6);
  ASSERT_TRUE(whole.kept);
  ASSERT_TRUE(whole.kept->staged);

  Recorder   rest;
  const auto resumed =
      solve_scene(f->scene, SolveKind::evolve, accuracy, &*whole.kept, rest);
  EXPECT_EQ(rest.times, (std::vector<double>{0.75, 1}));
  EXPECT_EQ(resumed.stages.size(), s.stages.size());
  EXPECT_EQ(resumed.last.T_tr, s.last.T_tr);
  EXPECT_EQ(resumed.last.a2, s.last.a2);
}

namespace
{
  /// Raises the interruption flag once the stationary answer is in, so that
  /// the error estimate's second solve stops (Interrupted) and fails.
  class InterruptBeforeEstimate : public SolveObserver<2>
  {
  public:
    void
    stationary_state(const FokkerPlanckProblem<2> &,
                     const dealii::Vector<double> &,
                     const Diagnostics &) override
    {
      request_interrupt(SIGINT);
    }
  };
} // namespace

// A second solve that fails costs the estimate, never the answer: the
// solution is the undisturbed run's, bitwise, without an estimate and with
// the failure's reason.
TEST(SolveScene, FailedEstimateKeepsTheAnswer)
{
  const auto       f        = scene(stationary_text("  set Error estimate = on\n"));
  const auto       accuracy = AccuracySettings::parse_parameters(f->scene.parameters);
  SolveObserver<2> quiet;
  const auto       whole =
      solve_scene(f->scene, SolveKind::stationary, accuracy, nullptr, quiet);
  ASSERT_TRUE(whole.estimate);

  InterruptBeforeEstimate interrupting;
  const auto              s =
      solve_scene(f->scene, SolveKind::stationary, accuracy, nullptr, interrupting);
  request_interrupt(0);
  EXPECT_FALSE(s.interrupted);
  EXPECT_FALSE(s.estimate);
  ASSERT_TRUE(s.estimate_failure);
  try
  {
    std::rethrow_exception(s.estimate_failure);
  }
  catch (const Interrupted &e)
  {
    EXPECT_NE(std::string(e.what()).find("interrupted during"), std::string::npos);
  }
  EXPECT_EQ(s.last.T_tr, whole.last.T_tr);
  EXPECT_EQ(s.last.a2, whole.last.a2);
  EXPECT_EQ(s.last.mass, whole.last.mass);
}
