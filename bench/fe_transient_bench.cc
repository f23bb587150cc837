// Speed of the time integrator (issue 10, "Speed where the study shows waste")
// and the transient work-precision study (issue 10; not yet run: docs/benchmarks.md).
// The refactorisation rules (StageRule, fe/time_integrator.h) run back to back
// in one process, so the ratios hold on a shared machine.
//
//   bench_fe_transient_bench targets [km]
//     (c) the hot-offset transient (M = 100, bath + Langevin gas, a Gaussian at
//         T = 1 moving at V = (0.1, 0.05), one relaxation time; L2 distance to
//         the exact Ornstein-Uhlenbeck solution): the issue-2 resolutions with
//         the former rule, the cache and rent-or-buy, then the settings that
//         reach 1e-5; km: the kramers-moyal rows below.
//   bench_fe_transient_bench km [former|cache|rent-or-buy]: Gas model =
//     kramers-moyal, M = 2, 10 relaxation times from a Gaussian at T_b,
//     Preconditioner = direct, output every 0.5: each rule (or one), with the
//     measured flop rates of factorisations and GMRES iterations.
//   bench_fe_transient_bench hot: the hot-offset target: the issue-2 Q4
//     run (former rule) against the 1e-5 settings, twice, CPU and wall seconds.
//   bench_fe_transient_bench lu: one factorisation of M - gamma K and ten
//     solves on the kramers-moyal M = 2 mesh, deal.II's UMFPACK wrapper against
//     SparseLU (fe/sparse_lu.h).
//   bench_fe_transient_bench study
//     CSV (stdout) of the work-precision study: the hot-offset start and a
//     start far from equilibrium (a cold Gaussian, T = 0.1, at V = (0.3, 0),
//     4.4 thermal speeds out), L2 error at one relaxation time against wall
//     time for DIRK orders 2-5 and the explicit method across tolerances and
//     element degrees 1-6 (scripts/accuracy_transients.sh plots it).
// Wall times cover the whole solve a run does: mesh, assembly, time
// integration, diagnostics; the CPU time of the same span (std::clock) is
// inflated far less by a busy machine. Built with the benchmarks, never run
// by ctest: run it by hand (docs/benchmarks.md).
#include <fe/fokker_planck.h>
#include <fe/sparse_lu.h>
#include <fe/time_integrator.h>
#include <kernels/stopwatch.h>
#include <tests/support/scene_builder.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

using namespace granbath;

namespace
{
  struct Case
  {
    std::string  start          = "hot"; ///< hot | far | km
    unsigned int degree         = 4;
    double       cells          = 1; ///< cells per thermal speed
    double       core           = 0; ///< core half width, 0 = automatic
    std::string  method         = "implicit";
    unsigned int order          = 5;
    double       rtol           = 1e-7;
    std::string  preconditioner = "auto";
    StageRule    rule           = StageRule::cache;
  };

  struct Result
  {
    unsigned int              dofs = 0;
    TimeIntegrationStatistics stats;
    double                    L2 = 0, L2_relative = 0, T_tr = 0, wall = 0, cpu = 0;
  };

  const char *
  rule_name(const StageRule rule)
  {
    return rule == StageRule::former  ? "former"
           : rule == StageRule::cache ? "cache"
                                      : "rent-or-buy";
  }

  std::string
  scene_text(const Case &c)
  {
    std::ostringstream s;
    s << "set Task = evolve\n"
      << "subsection Physics\n  set Intruder mass = " << (c.start == "km" ? 2 : 100)
      << "\nend\n";
    if (c.start == "km")
      s << "subsection Effects\n  set Gas model = kramers-moyal\nend\n";
    s << "subsection Discretization\n  set Element degree = " << c.degree << "\nend\n"
      << "subsection Mesh\n  set Cells per thermal speed = " << c.cells
      << "\n  set Core half width = " << c.core << "\nend\n"
      << "subsection Initial condition\n";
    if (c.start == "hot")
      s << "  set Temperature = 1\n  set Mean velocity = 0.1, 0.05\n";
    else if (c.start == "far")
      s << "  set Temperature = 0.1\n  set Mean velocity = 0.3, 0\n";
    else
      s << "  set Temperature = 1\n";
    s << "end\nsubsection Time stepping\n  set Method = " << c.method
      << "\n  set Order = " << c.order << "\n  set Relative tolerance = " << c.rtol
      << "\n  set Preconditioner = " << c.preconditioner << "\nend\n"
      << "subsection Output\n  set Progress = false\nend\n";
    return s.str();
  }

  Result
  run(const Case &c)
  {
    auto                f = granbath::testing::make_scene(scene_text(c));
    const Stopwatch     stopwatch;
    const std::clock_t  cpu_start = std::clock();
    FokkerPlanckProblem problem(f.scene);
    auto                h     = problem.initial_condition();
    const double        t_end = c.start == "km" ? 10.0 : 1.0;
    std::vector<double> times;
    if (c.start == "km") // the scene's default output interval, 0.5
      for (int k = 1; k <= 20; ++k)
        times.push_back(0.5 * k);
    else
      times.push_back(t_end);
    Diagnostics last{};
    Result      r;
    r.stats = integrate_linear_system(
        problem.mass_matrix(),
        problem.discrete_operator(),
        problem.time_settings(f.scene.time),
        problem.dof_weights(),
        0.0,
        times,
        h,
        [&](double                        t,
            const dealii::Vector<double> &y,
            const TimeIntegrationStatistics &)
        {
          if (t == t_end)
            last = problem.diagnostics(y, t);
        },
        IntegrationStart{},
        c.rule);
    r.wall        = stopwatch.seconds();
    r.cpu         = double(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    r.dofs        = problem.n_dofs();
    r.L2          = last.L2_exact;
    r.L2_relative = last.L2_exact_relative;
    r.T_tr        = last.T_tr;
    return r;
  }

  void
  table_header()
  {
    std::printf(
        "| case | degree | cells | core | dofs | method | rtol | preconditioner "
        "| rule | steps | stage solves | GMRES its | factorisations | "
        "fact./step | factorisation s | stage solves s | L2 error | wall s |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        "---|\n");
  }

  void
  table_row(const char *label, const Case &c, const Result &r)
  {
    const auto &s = r.stats;
    std::printf("| %s | Q%u | %g | %s | %u | %s%u | %.0e | %s | %s | %ld | %ld | %ld | "
                "%ld | %.2f | %.2f | %.2f | %.2e | %.2f |\n",
                label,
                c.degree,
                c.cells,
                c.core > 0 ? std::to_string(int(c.core)).c_str() : "auto",
                r.dofs,
                c.method == "implicit" ? "DIRK" : "ERK",
                c.order,
                c.rtol,
                c.preconditioner.c_str(),
                rule_name(c.rule),
                s.n_steps,
                s.n_linear_solves,
                s.n_krylov_iterations,
                s.n_factorizations,
                s.n_steps > 0 ? double(s.n_factorizations) / s.n_steps : 0.0,
                s.factorization_time_s,
                s.linear_solve_time_s,
                r.L2,
                r.wall);
    std::fflush(stdout);
  }

  void
  kramers_moyal(const std::string &only = "");

  /// The measured flop rates of the factorisations and of the GMRES
  /// iterations (the rent-or-buy rule's factorization_rate_ratio).
  void
  rates(const Result &r)
  {
    const auto &s = r.stats;
    if (s.factorization_flops > 0 && s.krylov_flops > 0)
      std::printf("  (factorisations %.3g flop/s, GMRES iterations %.3g flop/s, "
                  "ratio %.2f)\n",
                  s.factorization_flops / s.factorization_time_s,
                  s.krylov_flops / s.linear_solve_time_s,
                  (s.factorization_flops / s.factorization_time_s) /
                      (s.krylov_flops / s.linear_solve_time_s));
  }

  /// The hot-offset target (L2 1e-5): the issue-2 Q4 run with the former
  /// rule, then the settings that reach 1e-5 with the current one, twice
  /// each, in one run; wall and CPU seconds.
  void
  hot_target()
  {
    std::printf(
        "| case | degree | cells | core | dofs | rtol | preconditioner | rule | "
        "steps | GMRES its | factorisations | L2 error | wall s | CPU s |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<Case> cases;
    Case              baseline;
    baseline.core = 5;
    baseline.rule = StageRule::former;
    cases.push_back(baseline);
    for (const auto &[degree, cells] : {std::pair{5u, 0.75}, {6u, 0.6}})
      for (const char *pc : {"ilu", "direct"})
      {
        Case c;
        c.degree         = degree;
        c.cells          = cells;
        c.core           = 5;
        c.rtol           = 1e-6;
        c.preconditioner = pc;
        cases.push_back(c);
      }
    for (int repeat = 0; repeat < 2; ++repeat)
      for (const auto &c : cases)
      {
        const Result r = run(c);
        std::printf(
            "| (c) hot offset | Q%u | %g | %g | %u | %.0e | %s | %s | %ld | %ld | "
            "%ld | %.2e | %.2f | %.2f |\n",
            c.degree,
            c.cells,
            c.core,
            r.dofs,
            c.rtol,
            c.preconditioner.c_str(),
            rule_name(c.rule),
            r.stats.n_steps,
            r.stats.n_krylov_iterations,
            r.stats.n_factorizations,
            r.L2,
            r.wall,
            r.cpu);
        std::fflush(stdout);
      }
  }

  void
  targets(const bool with_km)
  {
    std::printf(
        "## (c) hot offset, t = 1: former rule and current in the same run\n\n");
    table_header();
    auto compare = [](Case c)
    {
      for (const auto rule :
           {StageRule::former, StageRule::cache, StageRule::rent_or_buy})
      {
        c.rule = rule;
        table_row("(c) hot offset", c, run(c));
      }
    };
    for (const auto &[degree, core] : {std::pair{3u, 0.0}, {4u, 5.0}, {5u, 5.0}})
    {
      Case c;
      c.degree = degree;
      c.core   = core;
      compare(c);
      c.preconditioner = "direct";
      compare(c);
    }
    std::printf("\n## (c) hot offset: settings for L2 1e-5\n\n");
    table_header();
    for (const auto &[degree, cells, rtol] : {std::tuple{5u, 0.75, 1e-6},
                                              {5u, 0.6, 1e-6},
                                              {6u, 0.5, 1e-6},
                                              {6u, 0.6, 1e-6},
                                              {6u, 0.5, 1e-5}})
      for (const char *pc : {"ilu", "direct"})
      {
        Case c;
        c.degree         = degree;
        c.cells          = cells;
        c.core           = 5;
        c.rtol           = rtol;
        c.preconditioner = pc;
        const Result r   = run(c);
        table_row("(c) hot offset", c, r);
        rates(r);
      }
    if (with_km)
      kramers_moyal();
  }

  void
  kramers_moyal(const std::string &only)
  {
    std::printf("\n## kramers-moyal, M = 2, t = 10 from a Gaussian at T_b\n\n");
    table_header();
    Case c;
    c.start          = "km";
    c.preconditioner = "direct";
    for (const auto rule :
         {StageRule::former, StageRule::cache, StageRule::rent_or_buy})
    {
      c.rule = rule;
      if (!only.empty() && only != rule_name(rule))
        continue;
      const Result r = run(c);
      table_row("kramers-moyal M = 2", c, r);
      rates(r);
      std::printf("  (T_tr(10) = %.10f)\n", r.T_tr);
    }
  }

  /// One factorisation of M - gamma K on the kramers-moyal M = 2 mesh and
  /// ten solves with it: deal.II's UMFPACK wrapper (the former rule's)
  /// against SparseLU, wall seconds and SparseLU's flop counts.
  void
  lu()
  {
    Case c;
    c.start                  = "km";
    auto                   f = granbath::testing::make_scene(scene_text(c));
    FokkerPlanckProblem    problem(f.scene);
    const auto            &op = problem.discrete_operator();
    dealii::Vector<double> b(problem.n_dofs()), x(problem.n_dofs());
    for (unsigned int i = 0; i < b.size(); ++i)
      b(i) = 1.0 + 1e-3 * (i % 7);
    std::printf("| gamma | solver | factorisation s | 10 solves s | factorisation "
                "flops | solve flops |\n|---|---|---|---|---|---|\n");
    for (const double gamma : {0.01, 0.1, 1.0})
    {
      dealii::SparseMatrix<double> A(problem.mass_matrix().get_sparsity_pattern());
      A.copy_from(problem.mass_matrix());
      A.add(-gamma, op.sparse());
      {
        DirectSolver    d;
        const Stopwatch w;
        d.initialize(A, op.low_rank().scaled(-gamma));
        const double    t_f = w.seconds();
        const Stopwatch ws;
        for (int k = 0; k < 10; ++k)
          d.vmult(x, b);
        std::printf(
            "| %g | deal.II UMFPACK | %.3f | %.3f | | |\n", gamma, t_f, ws.seconds());
      }
      {
        PreconditionerLU d;
        const Stopwatch  w;
        d.initialize(A, op.low_rank().scaled(-gamma));
        const double    t_f = w.seconds();
        const Stopwatch ws;
        for (int k = 0; k < 10; ++k)
          d.vmult(x, b);
        std::printf("| %g | SparseLU | %.3f | %.3f | %.3g | %.3g |\n",
                    gamma,
                    t_f,
                    ws.seconds(),
                    d.factorization_flops(),
                    d.solve_flops());
      }
      std::fflush(stdout);
    }
  }

  void
  study()
  {
    std::printf("start,method,order,rtol,degree,cells,dofs,steps,stage_solves,"
                "krylov_iterations,factorizations,L2,L2_relative,wall_s,cpu_s\n");
    auto row = [](const Case &c)
    {
      const Result r = run(c);
      std::printf("%s,%s,%u,%.0e,%u,%g,%u,%ld,%ld,%ld,%ld,%.4e,%.4e,%.4f,%.4f\n",
                  c.start.c_str(),
                  c.method.c_str(),
                  c.order,
                  c.rtol,
                  c.degree,
                  c.cells,
                  r.dofs,
                  r.stats.n_steps,
                  r.stats.n_linear_solves,
                  r.stats.n_krylov_iterations,
                  r.stats.n_factorizations,
                  r.L2,
                  r.L2_relative,
                  r.wall,
                  r.cpu);
      std::fflush(stdout);
    };
    for (const char *start : {"hot", "far"})
    {
      // Time integrators on a mesh whose space error is far below theirs.
      for (const unsigned int order : {2u, 3u, 4u, 5u})
        for (const double rtol : {1e-4, 1e-6, 1e-8})
        {
          Case c;
          c.start  = start;
          c.degree = 5;
          c.cells  = 0.75;
          c.core   = 5;
          c.order  = order;
          c.rtol   = rtol;
          row(c);
        }
      for (const double rtol : {1e-6})
      {
        Case c;
        c.start  = start;
        c.degree = 6;
        c.cells  = 0.75;
        c.core   = 5;
        c.method = "explicit";
        c.rtol   = rtol;
        row(c);
      }
      // Element degrees 1-6 at 1 and 2 cells per thermal speed (Q1-Q3) or
      // 0.5 and 1 (Q4-Q6), with a time error far below theirs.
      for (unsigned int degree = 1; degree <= 6; ++degree)
        for (const double cells : degree <= 3 ? std::vector<double>{1.0, 2.0}
                                              : std::vector<double>{0.5, 1.0})
        {
          Case c;
          c.start  = start;
          c.degree = degree;
          c.cells  = cells;
          c.core   = 5;
          c.rtol   = 1e-8;
          row(c);
        }
    }
  }
} // namespace

int
main(int argc, char **argv)
{
  const std::string mode = argc > 1 ? argv[1] : "targets";
  if (mode == "study")
    study();
  else if (mode == "lu")
    lu();
  else if (mode == "hot")
    hot_target();
  else if (mode == "km")
    kramers_moyal(argc > 2 ? argv[2] : "");
  else
    targets(argc > 2 && std::string(argv[2]) == "km");
  return 0;
}
