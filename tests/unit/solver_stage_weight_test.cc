// The weight of a mesh stage's Gaussian-ratio unknown (MeshDesign,
// solver/fokker_planck.h). A stage near the stationary state keeps the stationary
// weight G only while P/G stays below 1e6 on its mesh. A relaxing hot start
// keeps tails hotter than its own width: judged by its Gaussian, the near
// stage of the boltzmann hot start at M = 2 kept G while the transferred P
// had P/G = 3.5e10 at the mesh corners, and the tails undershot to -1.3e-10
// of max P (docs/stability.md, "The stage's weight"). The choice must look at
// the density the stage starts from, and a rebuild of the stage (a resumed
// or replayed run) must make the same choice without it.
#include <solver/fokker_planck.h>
#include <tests/support/scene_builder.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace granbath;

namespace
{
  /// Normalised isotropic Gaussian of \p variance at the origin (scaled
  /// units).
  double
  gaussian(const dealii::Point<2> &v, const double variance)
  {
    return std::exp(-v.norm_square() / (2 * variance)) / (2 * M_PI * variance);
  }

  /// An evolve scene at mass \p M with \p gas_model on Q2 elements.
  granbath::testing::SceneFixture
  stage_scene(const std::string &M, const std::string &gas_model)
  {
    return granbath::testing::make_scene(R"(
set Task = evolve
subsection Physics
  set Intruder mass = )" + M + R"(
end
subsection Effects
  set Gas model = )" + gas_model + R"(
end
subsection Discretization
  set Element degree = 2
end
)");
  }

  /// A near-stationary stage: from variance 1.07 to 1.01 of the stationary.
  MeshDesign<2>
  near_stationary_stage()
  {
    return {{{{0, 0, std::sqrt(1.07)}}, {{0, 0, std::sqrt(1.01)}}},
            {{0, 0, 1.07}},
            {},
            WeightChoice::none,
            "a near-stationary stage"};
  }
} // namespace

TEST(StageWeight, HotTailsOfTheStartingDensityTakeTheStagesOwnWeight)
{
  const auto    f      = stage_scene("100", "langevin");
  MeshDesign<2> design = near_stationary_stage();

  // Judged by its Gaussian start: P/G = 1.07^-1 e^{0.033 v^2}, below 1e6 out
  // to the mesh corners (|v| = 8 sqrt(2 x 1.07)).
  const FokkerPlanckProblem<2> by_gaussian(f.scene, design);
  EXPECT_EQ(by_gaussian.weight_choice(), granbath::WeightChoice::stationary);
  EXPECT_EQ(by_gaussian.unknown_description().find("own weight"), std::string::npos);

  // The same stage starting from a density with hotter tails (variance 1.3):
  // P/G = e^{0.115 v^2} / 1.3 reaches 7e6 at the corners.
  design.start_density = [](const dealii::Point<2> &v) { return gaussian(v, 1.3); };
  const FokkerPlanckProblem<2> by_density(f.scene, design);
  EXPECT_EQ(by_density.weight_choice(), granbath::WeightChoice::own);
  const std::string own = by_density.unknown_description();
  EXPECT_NE(own.find("own weight"), std::string::npos) << own;

  // Rebuilt without the density (a resume): the recorded choice, the same
  // weight.
  design.start_density = nullptr;
  design.weight        = by_density.weight_choice();
  const FokkerPlanckProblem<2> rebuilt(f.scene, design);
  EXPECT_EQ(rebuilt.weight_choice(), granbath::WeightChoice::own);
  EXPECT_EQ(rebuilt.unknown_description(), own);
  EXPECT_EQ(rebuilt.n_dofs(), by_density.n_dofs());
}

// The profile ratio of kramers-moyal gives way to the density by the same
// test (P/w above 1e6 on the mesh), which looks at the start's density too,
// and a rebuild takes the recorded choice.
TEST(StageWeight, HotTailsOfTheStartingDensityTakeTheDensityFromTheProfileRatio)
{
  const auto                   f      = stage_scene("5", "kramers-moyal");
  MeshDesign<2>                design = near_stationary_stage();
  const FokkerPlanckProblem<2> by_gaussian(f.scene, design);
  EXPECT_EQ(by_gaussian.weight_choice(), granbath::WeightChoice::profile);
  EXPECT_EQ(by_gaussian.unknown_description(), "profile-ratio");

  // A start 100 times as hot as the stationary state (remesh_kramers_moyal_hot
  // starts at 110 times T_tr); 25 times still keeps P/w below 1e6.
  design.start_density = [](const dealii::Point<2> &v) { return gaussian(v, 100.0); };
  const FokkerPlanckProblem<2> by_density(f.scene, design);
  EXPECT_EQ(by_density.weight_choice(), granbath::WeightChoice::density);
  EXPECT_EQ(by_density.unknown_description(), "density");

  design.start_density = nullptr;
  design.weight        = by_density.weight_choice();
  const FokkerPlanckProblem<2> rebuilt(f.scene, design);
  EXPECT_EQ(rebuilt.unknown_description(), "density");
}
