#pragma once
// Time integration of the linear, time-independent FE system M y' = K y with
// SUNDIALS ARKODE. This is the one thin adapter around deal.II 9.4's
// SUNDIALS::ARKode: its callbacks return int (9.5 changed them to void +
// exceptions), and nothing outside time_integrator.cc sees them.
//
// Implicit (DIRK): ARKODE is told the right-hand side is linear and time
// independent, so each stage is one linear solve with A = M - gamma K. We solve
// it with GMRES (relative residual 1e-10; products with the whole K, gain part
// included) preconditioned by ILU(0) of M - gamma_f S (S the sparse part of K)
// or by the exact direct solve of M - gamma_f K (a sparse LU of M - gamma_f S
// plus Woodbury for the low-rank gain part, fe/sparse_lu.h: one fill-reducing
// ordering per pattern, solves without iterative refinement). K does not
// change and gamma = h a_ii changes only with the step size, so a
// preconditioner built at gamma_f serves the stages and steps near it (GMRES
// on the true M - gamma K absorbs the mismatch), and the last three built are
// kept: a step cut short by an output time and the return to the run's step
// size cost none. When to build a new one: within 20% of gamma_f it serves
// (StageRule::cache, the default). StageRule::rent_or_buy, measured and not
// the default, keeps a direct factorisation while gamma/gamma_f stays in
// [1/4, 4] (the preconditioned operator's eigenvalues lie between 1 and
// gamma/gamma_f) and until the GMRES iterations beyond its first solve's have
// cost as much as the factorisation did, both counted in UMFPACK's flops
// (deterministic, so a resumed run decides as the uninterrupted one did); its
// inexact stage solves stop on ARKODE's weighted error. On the kramers-moyal
// M = 2 run it built more factorisations than the cache (32 against 26) and
// took 2.1x its time (docs/benchmarks.md). Measured on the M = 100 hot-start
// scene, ILU needs ~8 iterations per stage; on the tail-sized Kramers-Moyal
// meshes ILU stalls, so "auto" picks direct there.
// A jump kernel (boltzmann) couples every cell within its reach (at M = 2 all
// of them): "auto" then factorises only the near field, the entries of
// M - gamma K on the mesh's neighbour pattern plus the low-rank part, and the
// GMRES products with the whole K do the rest (docs/effect_boltzmann.md). A rank-one
// correction after each solve restores the exact discrete mass balance
// (1^T (M - gamma K) = c^T), so the mass stays at round-off however loose the
// Krylov tolerance.
// Explicit (ERK): the mass matrix is solved with its factorisation.
//
// Output times are hit exactly (ARKODE stop times), never interpolated: the
// dense-output interpolant is of lower order than the method and would pollute
// the measured errors. ARKODE is restarted at every output time, from the step
// size it would have tried next, with the stage preconditioners kept: the state
// at an output time (y, that step size, the kept preconditioners, the counts)
// then determines the rest of the run, so a run continued from a checkpoint
// at an output time takes exactly the uninterrupted run's steps
// (docs/stability.md, "Interruption and resume").

#include <fe/discrete_operator.h>
#include <fe/settings.h>

#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <functional>
#include <vector>

namespace granbath
{
  /// One stage preconditioner the integrator keeps: the gamma it was built
  /// at and what the refactorisation rule counts about it.
  struct StagePreconditionerState
  {
    double gamma = 0;
    /// GMRES iterations of its first stage solve (-1: not used yet), and the
    /// iterations beyond that count summed over its later solves.
    long baseline_iterations = -1;
    long excess_iterations   = 0;
  };

  struct TimeIntegrationStatistics
  {
    long   n_steps             = 0;
    long   n_rhs_evaluations   = 0;
    long   n_linear_solves     = 0;
    long   n_factorizations    = 0;
    long   n_krylov_iterations = 0;
    double wall_time_s         = 0;
    /// The step ARKODE would try next (the next segment starts with it).
    double next_step = 0;
    /// The stage preconditioners kept, least recently used first, and the
    /// index of the one in use (-1: none yet): a continued run rebuilds them.
    std::vector<StagePreconditionerState> preconditioners;
    int                                   current_preconditioner = -1;
    /// Of the wall time: building stage preconditioners, and the stage
    /// solves (GMRES with its products and preconditioner applications).
    double factorization_time_s = 0;
    double linear_solve_time_s  = 0;
    /// Floating-point operations of the factorisations built and of the
    /// GMRES iterations (products, orthogonalisation, preconditioner), as
    /// the rule counts them.
    double factorization_flops = 0;
    double krylov_flops        = 0;
    /// The integration stopped early because interrupt_requested()
    /// (kernels/interrupt.h): y is not at an output time.
    bool interrupted = false;
  };

  /// When the time integrator builds a new stage preconditioner (above).
  /// former: one kept, rebuilt when gamma moves by 20%, with deal.II's
  /// UMFPACK wrapper (the code before issue 10, the benchmarks' baseline);
  /// cache: the last three kept on the 20% rule, fe/sparse_lu.h;
  /// rent_or_buy: the cache with the wider band for direct factorisations
  /// (measured slower: docs/benchmarks.md).
  enum class StageRule
  {
    former,
    cache,
    rent_or_buy
  };

  /// Where an integration starts when it continues an earlier one from its
  /// state at an output time (a checkpoint); the defaults start afresh.
  struct IntegrationStart
  {
    TimeIntegrationStatistics statistics; ///< counts so far, next step, preconditioners
    bool                      observe_start = true; ///< call the observer at t0
  };

  /// Integrate M y' = K y from \p t0 (\p settings.preconditioner resolved:
  /// ilu, direct or near-field, see FokkerPlanckProblem::time_settings) (\p
  /// tolerance_weights: the absolute tolerance of component i is absolute_tolerance /
  /// tolerance_weights[i]) through \p output_times (increasing, all > t0), calling \p
  /// observer(t, y, statistics so far) at t0 and at each output time. Polls
  /// interrupt_requested() in every right-hand side and linear solve and then
  /// returns at once with statistics.interrupted set (y is then not a state of
  /// the run; the last observed one is).
  TimeIntegrationStatistics
  integrate_linear_system(
      const dealii::SparseMatrix<double>                           &mass,
      const DiscreteOperator                                       &op,
      const TimeSteppingSettings                                   &settings,
      const dealii::Vector<double>                                 &tolerance_weights,
      double                                                        t0,
      const std::vector<double>                                    &output_times,
      dealii::Vector<double>                                       &y,
      const std::function<void(double,
                               const dealii::Vector<double> &,
                               const TimeIntegrationStatistics &)> &observer,
      const IntegrationStart                                       &start = {},
      StageRule rule = StageRule::cache);
} // namespace granbath
