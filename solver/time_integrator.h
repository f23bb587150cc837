#pragma once
// Time integration of the linear, time-independent FE system M y' = K y with
// SUNDIALS ARKODE. This is the one thin adapter around deal.II 9.4's
// SUNDIALS::ARKode: its callbacks return int (9.5 changed them to void +
// exceptions), and nothing outside time_integrator.cc sees them.
//
// Implicit (DIRK): ARKODE is told the right-hand side is linear and time
// independent, so each stage is one linear solve with A = M - gamma K. We solve
// it with GMRES (relative residual 1e-10; products with the whole K, gain part
// included) preconditioned by the exact direct solve of M - gamma0 K (UMFPACK
// of M - gamma0 S plus Woodbury for the low-rank gain part,
// solver/discrete_operator.h; S the sparse part of K) or by ILU(0) of
// M - gamma0 S, rebuilt only when gamma drifts by more than 20%. The direct
// factorisation's answer is tried first: when gamma0 is ARKODE's gamma, one
// residual check accepts it and GMRES is not entered. Its solves are the LU's
// two triangular sweeps without UMFPACK's iterative refinement (4.4x cheaper,
// solver/sparse_lu.h), and every stage matrix reuses the first one's symbolic
// analysis. "auto" picks direct: 2.4-3.6x faster than ILU-GMRES (~8
// iterations per stage) on the Ornstein-Uhlenbeck foundation bench, and ILU
// stalls on the tail-sized Kramers-Moyal meshes (docs/benchmarks.md, "Stage
// solves").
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
// size it would have tried next, with the stage factorisation kept: the state
// at an output time (y, that step size, the factorisation's gamma, the counts)
// then determines the rest of the run, so a run continued from a checkpoint
// at an output time takes exactly the uninterrupted run's steps
// (docs/stability.md, "Interruption and resume").

#include <solver/discrete_operator.h>
#include <solver/settings.h>

#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <functional>
#include <string>
#include <vector>

namespace granbath
{
  struct TimeIntegrationStatistics
  {
    long   n_steps             = 0;
    long   n_rhs_evaluations   = 0;
    long   n_linear_solves     = 0;
    long   n_factorizations    = 0;
    long   n_krylov_iterations = 0;
    long   n_mass_solves       = 0;
    double wall_time_s         = 0;
    /// Where the wall time went: stage factorisations, stage solves (the
    /// Krylov solves with their preconditioner), mass-matrix solves.
    double factorization_time_s = 0;
    double linear_solve_time_s  = 0;
    double mass_solve_time_s    = 0;
    /// The step ARKODE would try next (the next segment starts with it).
    double next_step = 0;
    /// The gamma of the stage factorisation in use (-1: none yet).
    double factorized_gamma = -1;
    /// The integration stopped early because interrupt_requested()
    /// (kernels/interrupt.h): y is not at an output time.
    bool interrupted = false;
  };

  /// Where an integration starts when it continues an earlier one from its
  /// state at an output time (a checkpoint); the defaults start afresh.
  struct IntegrationStart
  {
    TimeIntegrationStatistics statistics;           ///< counts so far, next step, gamma
    bool                      observe_start = true; ///< call the observer at t0
  };

  /// The smallest absolute tolerance (on P') ARKODE's error test can hold
  /// on a long horizon: below it the test sees the round-off of the stage
  /// solves once the steps reach Time stepping/Maximum step at the
  /// stationary state (measured: 1e-13 and 1e-14 failed on a 1e4-relaxation-
  /// time evolve at M = 100, docs/accuracy.md "Long horizons").
  constexpr double min_absolute_tolerance = 1e-12;

  /// The one-line report of an ARKODE failure with \p status at scaled time
  /// \p t after a step \p last_step: the changes of \p settings that may
  /// help, only those that differ from what the run used.
  std::string
  failure_message(const TimeSteppingSettings &settings,
                  int                         status,
                  double                      t,
                  double                      last_step);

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
      const IntegrationStart                                       &start = {});
} // namespace granbath
