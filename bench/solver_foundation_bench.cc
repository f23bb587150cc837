// Benchmark of the FE foundation (issue 2): wall time and error of
//  (a) the direct stationary solve of the paper scene M = 100 (Langevin gas +
//      bath), error = |T_tr/T_tr_theory - 1|, at three resolutions;
//  (b) a 10-relaxation-time evolution of the same scene from a Gaussian at
//      T_b = 1 (the shipped scene parameters/paper/fig1_M100_langevin.prm),
//      error = L2 distance to the exact OU solution at t = 10 (scaled units);
//  (c) the transient a user would otherwise run with an exponentially fitted
//      finite-difference FP solver: an offset hot Gaussian (T = 1, V = (0.1,
//      0.05)) evolved for one relaxation time, error = L2 distance to the exact
//      solution. (The reference: fplanck-style FD reaches 1e-4 in about 2 s.)
// (b) and (c) run each resolution twice in the same process, with the stage
// solves' default (the direct factorisation) and with ILU(0)-GMRES; the last column is
// the ILU run's wall time over the default's (docs/benchmarks.md, "Stage solves").
// Prints a markdown table. Not a test: run it by hand (docs/benchmarks.md).
#include <kernels/stopwatch.h>
#include <solver/fokker_planck.h>
#include <solver/time_integrator.h>
#include <tests/support/scene_builder.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

using namespace granbath;

namespace
{
  std::string
  scene_text(const std::string &task,
             const unsigned int degree,
             const double       cells,
             const std::string &initial,
             const double       core = 0)
  {
    return "set Task = " + task + R"(
subsection Physics
  set Intruder mass = 100
end
subsection Discretization
  set Element degree = )" +
           std::to_string(degree) + R"(
end
subsection Mesh
  set Cells per thermal speed = )" +
           std::to_string(cells) + R"(
  set Core half width = )" +
           std::to_string(core) + R"(
end
subsection Initial condition
)" + initial +
           R"(
end
subsection Output
  set Progress = false
end
)";
  }

  /// Wall seconds of one evolution; prints its row (\p baseline_wall > 0:
  /// with the ratio baseline_wall / this run's).
  double
  evolve_row(const char        *label,
             const std::string &text,
             const double       t_end,
             const std::string &preconditioner,
             const double       baseline_wall = 0)
  {
    auto                   f = granbath::testing::make_scene(text);
    const Stopwatch        stopwatch;
    FokkerPlanckProblem<2> problem(f.scene);
    auto                   h = problem.initial_condition();
    Diagnostics            last{};
    TimeSteppingSettings   time = f.scene.time;
    time.preconditioner =
        parse_choice(preconditioner, TimeSteppingSettings::preconditioner_words);
    const auto        stats = integrate_linear_system(problem.mass_matrix(),
                                               problem.discrete_operator(),
                                               problem.time_settings(time),
                                               problem.dof_weights(),
                                               0.0,
                                               {t_end},
                                               h,
                                               [&](double                        t,
                                                   const dealii::Vector<double> &y,
                                                   const TimeIntegrationStatistics &)
                                               { last = problem.diagnostics(y, t); });
    const double      wall  = stopwatch.seconds();
    const std::string ratio =
        baseline_wall > 0 ? std::to_string(baseline_wall / wall).substr(0, 4) + "x"
                          : "";
    std::printf(
        "| %s | Q%u | %g | %s | %u | %s | %s | %ld | %.2e | %.2e | %.2f | %s |\n",
        label,
        f.scene.degree,
        f.scene.mesh.cells_per_thermal_speed,
        f.scene.mesh.core_half_width > 0
            ? std::to_string(int(f.scene.mesh.core_half_width)).c_str()
            : "auto",
        problem.n_dofs(),
        problem.unknown_kind() == Unknown::density ? "density" : "ratio",
        choice_word(problem.time_settings(time).preconditioner,
                    TimeSteppingSettings::preconditioner_words)
            .c_str(),
        stats.n_steps,
        last.L2_exact,
        last.L2_exact_relative,
        wall,
        ratio.c_str());
    return wall;
  }

  void
  evolve_rows(const char *label, const std::string &text, const double t_end)
  {
    const double ilu = evolve_row(label, text, t_end, "ilu");
    evolve_row(label, text, t_end, "auto", ilu);
  }
} // namespace

int
main()
{
  std::printf("## (a) stationary solve, M = 100\n\n");
  std::printf(
      "| degree | cells per thermal speed | dofs | rel. error of T_tr | wall s |\n");
  std::printf("|---|---|---|---|---|\n");
  for (const auto &[degree, cells] :
       {std::pair{2u, 0.5}, std::pair{3u, 1.0}, std::pair{4u, 1.0}})
  {
    auto f = granbath::testing::make_scene(scene_text("stationary", degree, cells, ""));
    const Stopwatch        stopwatch;
    FokkerPlanckProblem<2> problem(f.scene);
    const auto             d = problem.diagnostics(problem.stationary_solution(), 0.0);
    const double           wall = stopwatch.seconds();
    std::printf("| Q%u | %g | %u | %.1e | %.3f |\n",
                degree,
                cells,
                problem.n_dofs(),
                std::abs(d.T_tr / f.scene.reference_theory().T_tr - 1),
                wall);
  }

  std::printf("\n## (b) 10 relaxation times from a Gaussian at T_b, and (c) hot offset "
              "start, 1 relaxation time\n\n");
  std::printf(
      "| case | degree | cells per thermal speed | core half width | dofs | unknown "
      "| stage solves | steps | L2 error | relative L2 | wall s | ILU / default |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  struct Resolution
  {
    unsigned int degree;
    double       cells, core;
  };
  for (const auto &r : {Resolution{3, 1, 0}, Resolution{4, 1, 0}, Resolution{5, 1, 6}})
    evolve_rows(
        "(b) T0 = T_b, t = 10",
        scene_text("evolve", r.degree, r.cells, "  set Temperature = 1", r.core),
        10.0);
  for (const auto &r : {Resolution{3, 1, 0}, Resolution{4, 1, 5}, Resolution{5, 1, 5}})
    evolve_rows("(c) hot offset, t = 1",
                scene_text("evolve",
                           r.degree,
                           r.cells,
                           "  set Temperature = 1\n  set Mean velocity = 0.1, 0.05",
                           r.core),
                1.0);
  return 0;
}
