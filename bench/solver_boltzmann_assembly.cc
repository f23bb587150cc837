// Cost of the full linear Boltzmann operator (Gas model = boltzmann; issue 9,
// docs/benchmarks.md 'Boltzmann operator'). A plain main printing two tables:
//
//   ./build/bin/bench_solver_boltzmann_assembly [repeats]
//
// 1. Assembly time, matrix entries and matrix storage against dofs at
//    M = 2, 25 and 1e4 (the kernel's reach: the whole domain, a few cells,
//    a fraction of a cell), on the paper's Fig. 1 physics with an explicit
//    uniform domain of 8 thermal speeds, Q4, 0.5, 0.75 and 1 cells per thermal
//    speed; the kramers-moyal assembly on the same mesh and their ratio, in
//    the same run (the machine's speed drifts; the ratio does not).
// 2. The M = 2 stationary target: T_tr to 1e-6 relative, the whole run (mesh,
//    assembly, solve) on Q4, 0.7 cells per thermal speed, 7 thermal speeds,
//    its error against the default mesh's T_tr (itself 1.3e-8 from the
//    1.5-cell mesh, docs/effect_boltzmann.md), and the time relative to the
//    default mesh's run.
// Times are the minimum over the repeats (wall clock, 2 threads for the jump
// assembly).
#include <app/scene.h>
#include <kernels/stopwatch.h>
#include <solver/fokker_planck.h>

#include <deal.II/base/parameter_handler.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

namespace
{
  /// A scene and the parameter handler it points into (kept alive with it).
  struct SceneWithParameters
  {
    std::unique_ptr<dealii::ParameterHandler> prm;
    granbath::Scene                           scene;
  };

  SceneWithParameters
  scene(const double       M,
        const std::string &model,
        const std::string &mesh,
        const unsigned int degree = 4)
  {
    auto  handler = std::make_unique<dealii::ParameterHandler>();
    auto &prm     = *handler;
    granbath::declare_scene_parameters(prm);
    prm.parse_input_from_string(
        "set Task = stationary\n"
        "subsection Physics\n  set Intruder mass = " +
        std::to_string(M) +
        "\n  set Restitution coefficient = 0.8\n  set Packing fraction = 0.00785\n"
        "end\n"
        "subsection Effects\n  set Gas model = " +
        model + "\nend\nsubsection Mesh\n" + mesh +
        "end\n"
        "subsection Discretization\n  set Element degree = " +
        std::to_string(degree) + "\nend\n");
    granbath::Scene parsed = granbath::parse_scene(prm);
    return {std::move(handler), std::move(parsed)};
  }

  struct Timing
  {
    double       assembly = 1e300, total = 1e300, T_tr = 0, memory_mb = 0;
    unsigned int n_dofs  = 0;
    std::size_t  entries = 0;
  };

  Timing
  measure(const SceneWithParameters &fixture,
          const unsigned int         repeats,
          const bool                 solve)
  {
    const granbath::Scene &s = fixture.scene;
    Timing                 t;
    for (unsigned int r = 0; r < repeats; ++r)
    {
      const granbath::Stopwatch        stopwatch;
      granbath::FokkerPlanckProblem<2> problem(s);
      // The operator's and the mass matrix's values plus one column index
      // per entry (the process's resident size is not a per-case measure:
      // freed memory stays with the allocator).
      t.memory_mb = 2 * 12.0 * problem.n_matrix_entries() / 1e6;
      if (solve)
        t.T_tr = problem.diagnostics(problem.stationary_solution(), 0.0).T_tr;
      t.total    = std::min(t.total, stopwatch.seconds());
      t.assembly = std::min(t.assembly, problem.assembly_time_s());
      t.n_dofs   = problem.n_dofs();
      t.entries  = problem.n_matrix_entries();
    }
    return t;
  }
} // namespace

int
main(int argc, char **argv)
{
  const unsigned int repeats = argc > 1 ? std::atoi(argv[1]) : 1;
  std::printf("| M | cells/thermal speed | dofs | boltzmann assembly [s] | matrix "
              "entries | matrices [MB] | kramers-moyal assembly [s] | ratio |\n"
              "|---|---|---|---|---|---|---|---|\n");
  for (const double M : {2.0, 25.0, 1e4})
    for (const double cells : {0.5, 0.75, 1.0})
    {
      const std::string mesh =
          "  set Domain half width = 8\n  set Core half width = 8\n"
          "  set Cells per thermal speed = " +
          std::to_string(cells) + "\n";
      const Timing b  = measure(scene(M, "boltzmann", mesh), repeats, false);
      const Timing km = measure(scene(M, "kramers-moyal", mesh), repeats, false);
      std::printf("| %g | %g | %u | %.2f | %zu | %.0f | %.4f | %.0fx |\n",
                  M,
                  cells,
                  b.n_dofs,
                  b.assembly,
                  b.entries,
                  b.memory_mb,
                  km.assembly,
                  b.assembly / km.assembly);
      std::fflush(stdout);
    }

  const Timing reference = measure(scene(2, "boltzmann", ""), repeats, true);
  const Timing target    = measure(scene(2,
                                      "boltzmann",
                                      "  set Cells per thermal speed = 0.7\n"
                                         "  set Number of thermal speeds = 7\n"),
                                repeats,
                                true);
  std::printf("\n| M = 2 stationary | dofs | T_tr | relative to the default mesh | "
              "run [s] | matrices [MB] |\n|---|---|---|---|---|---|\n");
  std::printf("| default mesh (Q4, 1 cell, 8 speeds) | %u | %.10f | | %.2f | %.0f |\n",
              reference.n_dofs,
              reference.T_tr,
              reference.total,
              reference.memory_mb);
  std::printf(
      "| target mesh (Q4, 0.7 cells, 7 speeds) | %u | %.10f | %.1e | %.2f (%.2fx "
      "the default) | %.0f |\n",
      target.n_dofs,
      target.T_tr,
      std::abs(target.T_tr / reference.T_tr - 1),
      target.total,
      target.total / reference.total,
      target.memory_mb);
  return 0;
}
