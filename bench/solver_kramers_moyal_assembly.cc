// Assembly cost of the exact-coefficient Kramers-Moyal operator against the
// Langevin one on the same mesh, and the stationary solve time (issue 3;
// docs/benchmarks.md 'Kramers-Moyal assembly'). A plain main printing a table:
//
//   ./build/bin/bench_solver_kramers_moyal_assembly [repeats]
//
// Same mesh for both models: the paper's Fig. 1 physics at M = 100 with an
// explicit domain (8 thermal speeds, uniform), so that the kramers-moyal tail
// sizing does not change the mesh; Q4 with 1, 2, 4 cells per thermal speed.
// Both models are assembled with the density unknown (what kramers-moyal
// uses) and Langevin also with its default Gaussian-ratio unknown. Times are
// the minimum over the repeats (wall clock, one core).
#include <app/scene.h>
#include <kernels/stopwatch.h>
#include <solver/fokker_planck.h>

#include <deal.II/base/parameter_handler.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace
{
  struct Timing
  {
    double       assembly    = 1e300;
    double       coefficient = 1e300;
    double       solve       = 1e300;
    unsigned int n_dofs      = 0;
    unsigned int n_cells     = 0;
  };

  Timing
  measure(const std::string &model,
          const std::string &unknown,
          const double       cells,
          const unsigned int repeats)
  {
    Timing t;
    for (unsigned int r = 0; r < repeats; ++r)
    {
      dealii::ParameterHandler prm;
      granbath::declare_scene_parameters(prm);
      prm.parse_input_from_string(
          "set Task = stationary\n"
          "subsection Physics\n  set Intruder mass = 100\nend\n"
          "subsection Effects\n  set Gas model = " +
          model +
          "\nend\n"
          "subsection Mesh\n  set Domain half width = 8\n  set Core half width = 8\n"
          "  set Cells per thermal speed = " +
          std::to_string(cells) +
          "\nend\n"
          "subsection Discretization\n  set Element degree = 4\n  set Unknown = " +
          unknown + "\nend\n");
      const granbath::Scene            scene = granbath::parse_scene(prm);
      granbath::FokkerPlanckProblem<2> problem(scene);
      const granbath::Stopwatch        stopwatch;
      const auto                       h     = problem.stationary_solution();
      const double                     solve = stopwatch.seconds();
      t.assembly    = std::min(t.assembly, problem.assembly_time_s());
      t.coefficient = std::min(t.coefficient, problem.coefficient_time_s());
      t.solve       = std::min(t.solve, solve);
      t.n_dofs      = problem.n_dofs();
      t.n_cells     = problem.n_cells();
      if (h.size() == 0)
        std::abort();
    }
    return t;
  }
} // namespace

int
main(int argc, char **argv)
{
  const unsigned int repeats = argc > 1 ? std::atoi(argv[1]) : 5;
  std::printf(
      "| cells/thermal speed | cells | dofs | model (unknown) | assembly [ms] | of "
      "which coefficients [ms] | KM / Langevin (same unknown) | stationary solve "
      "[ms] |\n|---|---|---|---|---|---|---|---|\n");
  for (const double cells : {1.0, 2.0, 4.0})
  {
    const Timing lg  = measure("langevin", "gaussian-ratio", cells, repeats);
    const Timing ld  = measure("langevin", "density", cells, repeats);
    const Timing km  = measure("kramers-moyal", "density", cells, repeats);
    const auto   row = [&](const char *name, const Timing &t, const double ratio)
    {
      std::printf("| %g | %u | %u | %s | %.2f | %.2f | %s | %.1f |\n",
                  cells,
                  t.n_cells,
                  t.n_dofs,
                  name,
                  1e3 * t.assembly,
                  1e3 * t.coefficient,
                  ratio > 0 ? (std::to_string(ratio).substr(0, 4) + "x").c_str() : "",
                  1e3 * t.solve);
    };
    row("langevin (gaussian-ratio)", lg, 0);
    row("langevin (density)", ld, 0);
    row("kramers-moyal (density)", km, km.assembly / ld.assembly);
  }
  return 0;
}
