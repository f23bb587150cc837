#pragma once
// Scenes shared by a unit test and its slow part (tests/unit/*_slow_test.cc,
// label slow: the tests over about 15 s, run by scripts/test.sh --all).
#include <tests/support/scene_builder.h>

#include <string>

namespace granbath::testing
{
  /// The paper's compare setting (alpha = 0.8, phi = 0.00785, bath on) at
  /// intruder mass \p M with \p gas_model, a Monte Carlo of 4000 walkers.
  inline std::string
  paper_compare_scene(const double M, const std::string &gas_model = "langevin")
  {
    return "set Task = compare\n"
           "subsection Physics\n"
           "  set Intruder mass           = " +
           std::to_string(M) +
           "\n"
           "  set Restitution coefficient = 0.8\n"
           "  set Packing fraction        = 0.00785\n"
           "end\n"
           "subsection Effects\n"
           "  set Gas model = " +
           gas_model +
           "\n"
           "end\n"
           "subsection Monte Carlo\n"
           "  set Walkers                      = 4000\n"
           "  set Seed                         = 4711\n"
           "  set Threads                      = 2\n"
           "  set Measurement relaxation times = 250\n"
           "end\n"
           "subsection Output\n"
           "  set Progress = false\n"
           "end\n";
  }

  /// The paper's physics at M = 2 with the full collision operator, 0.5 cells
  /// per thermal speed, and \p extra (the task, the start).
  inline SceneFixture
  boltzmann_M2_scene(const std::string &extra)
  {
    return make_scene(R"(
subsection Physics
  set Intruder mass = 2
end
subsection Effects
  set Gas model = boltzmann
end
subsection Mesh
  set Cells per thermal speed = 0.5
end
)" + extra);
  }
} // namespace granbath::testing
