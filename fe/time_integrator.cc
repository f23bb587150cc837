#include "time_integrator.h"

#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/solver_gmres.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/sparse_ilu.h>
#include <deal.II/sundials/arkode.h>
#include <deal.II/sundials/n_vector.h>
#include <deal.II/sundials/n_vector.templates.h>

#include <arkode/arkode_arkstep.h>

#include <fe/sparse_lu.h>
#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>

#include <algorithm>
#include <cmath>
#include <list>
#include <memory>
#include <stdexcept>
#include <string>

namespace granbath
{
  using dealii::SparseMatrix;
  using dealii::Vector;

  namespace
  {
    /// The stage preconditioners for M - gamma K (ILU(0) of M - gamma S, the
    /// exact direct solve of M - gamma K, or the direct solve of its near
    /// field: the entries on the mesh's neighbour pattern plus the low-rank
    /// part), each built at one gamma_f and used for the stages whose gamma
    /// the rule (time_integrator.h) lets it serve; the last three are kept,
    /// least recently used first. \p mass_matrix is on the pattern the
    /// factorisation uses (the near field's for near-field).
    class StagePreconditioners
    {
    public:
      StagePreconditioners(const SparseMatrix<double> &mass_matrix,
                           const DiscreteOperator     &discrete_operator,
                           const std::string          &kind,
                           const StageRule             stage_rule,
                           TimeIntegrationStatistics  &statistics)
          : mass(mass_matrix), op(discrete_operator), use_ilu(kind == "ilu"),
            near_field(kind == "near-field"), rule(stage_rule), stats(statistics)
      {
        if (near_field)
        {
          if (op.near_field() == nullptr)
            throw std::logic_error("near-field preconditioner for an operator without "
                                   "a near field");
          restrict_to_pattern(op.sparse(), *op.near_field(), near_op);
        }
        // One GMRES iteration: the product with M - gamma K (the sparse
        // parts and the low-rank one), the orthogonalisation (~5 vectors on
        // average) and the preconditioner (added per factorisation).
        const double n = mass.m();
        product_flops =
            2.0 * (mass.n_nonzero_elements() +
                   (near_field ? near_op : op.sparse()).n_nonzero_elements()) +
            4.0 * op.low_rank().rank() * n + 20.0 * n;
      }

      /// Makes the preconditioner for \p gamma the current one: the nearest
      /// kept one if the rule lets it serve, else a new one.
      void
      select(const double gamma)
      {
        auto best = entries.end();
        for (auto it = entries.begin(); it != entries.end(); ++it)
          if (best == entries.end() || distance(*it, gamma) < distance(*best, gamma))
            best = it;
        if (best == entries.end() || !serves(*best, gamma))
          best = build(gamma);
        entries.splice(entries.end(), entries, best);
        current = &entries.back();
      }

      double
      current_gamma() const
      {
        return current->state.gamma;
      }

      /// Counts a stage solve's GMRES iterations against the current one.
      void
      record(const long iterations)
      {
        auto &s = current->state;
        if (s.baseline_iterations < 0)
          s.baseline_iterations = iterations;
        else
          s.excess_iterations += std::max(0L, iterations - s.baseline_iterations);
        stats.krylov_flops += iterations * (product_flops + current->solve_flops);
      }

      /// The ones an earlier run kept, rebuilt in its order (not counted:
      /// the earlier run counted them).
      void
      restore(const std::vector<StagePreconditionerState> &kept, const int in_use)
      {
        for (const auto &k : kept)
        {
          entries.emplace_back();
          factorize(entries.back(), k.gamma);
          entries.back().state = k;
        }
        current = nullptr;
        int i   = 0;
        for (auto &e : entries)
          if (i++ == in_use)
            current = &e;
      }

      /// What a checkpoint records: the kept ones in order and which is in use.
      void
      save(TimeIntegrationStatistics &s) const
      {
        s.preconditioners.clear();
        s.current_preconditioner = -1;
        for (const auto &e : entries)
        {
          if (&e == current)
            s.current_preconditioner = s.preconditioners.size();
          s.preconditioners.push_back(e.state);
        }
      }

      void
      vmult(Vector<double> &dst, const Vector<double> &src) const
      {
        if (use_ilu)
          current->ilu.vmult(dst, src);
        else if (rule == StageRule::former)
          current->umfpack.vmult(dst, src);
        else
          current->lu.vmult(dst, src);
      }

    private:
      struct Entry
      {
        StagePreconditionerState  state;
        PreconditionerLU          lu;
        DirectSolver              umfpack; ///< the former rule's
        dealii::SparseILU<double> ilu;
        double                    factorization_flops = 0, solve_flops = 0;
      };

      static double
      distance(const Entry &e, const double gamma)
      {
        return std::abs(std::log(gamma / e.state.gamma));
      }

      /// Whether \p e may precondition the stage at \p gamma.
      bool
      serves(const Entry &e, const double gamma) const
      {
        if (rule != StageRule::rent_or_buy || use_ilu)
          return std::abs(gamma / e.state.gamma - 1.0) <= 0.2;
        // Rent or buy: the iterations beyond the first solve's are the rent
        // of an inexact factorisation; buy a new one once they have cost as
        // much as this one did. A factorisation runs at a higher rate than
        // the iterations' sparse products (dense kernels):
        // factorization_rate_ratio, measured (docs/benchmarks.md).
        const double ratio = std::max(gamma / e.state.gamma, e.state.gamma / gamma);
        const double rent = e.state.excess_iterations * (product_flops + e.solve_flops);
        return ratio <= max_band &&
               rent * factorization_rate_ratio < e.factorization_flops;
      }

      std::list<Entry>::iterator
      build(const double gamma)
      {
        const std::size_t capacity = rule == StageRule::former ? 1 : 3;
        if (entries.size() < capacity)
          entries.emplace_front();
        // The least recently used (the front) is replaced.
        Entry &e = entries.front();
        e.state  = StagePreconditionerState{};
        factorize(e, gamma);
        ++stats.n_factorizations;
        stats.factorization_flops += e.factorization_flops;
        return entries.begin();
      }

      void
      factorize(Entry &e, const double gamma)
      {
        const Stopwatch stopwatch;
        shifted.reinit(mass.get_sparsity_pattern());
        shifted.copy_from(mass);
        shifted.add(-gamma, near_field ? near_op : op.sparse());
        if (use_ilu)
        {
          e.ilu.initialize(shifted);
          e.solve_flops = 2.0 * shifted.n_nonzero_elements();
        }
        else if (rule == StageRule::former)
          e.umfpack.initialize(shifted, op.low_rank().scaled(-gamma));
        else
        {
          if (ordering == nullptr)
          {
            // The ordering of every factorisation of the run, from M - K
            // (one relaxation time; fe/sparse_lu.h): not from the first
            // gamma, which a resumed run does not see.
            SparseMatrix<double> reference(mass.get_sparsity_pattern());
            reference.copy_from(mass);
            reference.add(-1.0, near_field ? near_op : op.sparse());
            ordering = std::make_unique<LUOrdering>(reference);
          }
          e.lu.initialize(shifted, op.low_rank().scaled(-gamma), ordering.get());
          e.factorization_flops = e.lu.factorization_flops();
          e.solve_flops         = e.lu.solve_flops();
        }
        e.state.gamma = gamma;
        stats.factorization_time_s += stopwatch.seconds();
      }

      /// The widest gamma/gamma_f (or its inverse) a factorisation serves.
      static constexpr double max_band = 4.0;
      /// A factorisation's flop rate over that of a GMRES iteration's
      /// products and solves: 6.6e8 against 3.2e8 flop/s on the
      /// kramers-moyal M = 2 mesh (bench_fe_transient_bench km rent-or-buy,
      /// docs/benchmarks.md).
      static constexpr double factorization_rate_ratio = 2.0;

      const SparseMatrix<double> &mass;
      const DiscreteOperator     &op;
      const bool                  use_ilu, near_field;
      const StageRule             rule;
      TimeIntegrationStatistics  &stats;
      SparseMatrix<double>        near_op; ///< S on the near field (near-field only)
      SparseMatrix<double>        shifted;
      double                      product_flops = 0;
      std::unique_ptr<LUOrdering> ordering; ///< shared by the direct ones
      std::list<Entry>            entries;  ///< least recently used first
      Entry                      *current = nullptr;
    };

    /// W B W^-1 for a diagonal W: a stage operator or preconditioner B in
    /// the variables W x (fe/time_integrator.cc, the inexact stage solves).
    template <class Matrix> struct Scaled
    {
      const Matrix         &wrapped;
      const Vector<double> &w;
      void
      vmult(Vector<double> &dst, const Vector<double> &src) const
      {
        Vector<double> unscaled(src);
        for (unsigned int i = 0; i < src.size(); ++i)
          unscaled(i) /= w(i);
        wrapped.vmult(dst, unscaled);
        dst.scale(w);
      }
    };

    /// Adapts a SUNDIALS operator/preconditioner to deal.II's solver interface.
    template <class Sundials> struct AsMatrix
    {
      Sundials &wrapped;
      void
      vmult(Vector<double> &dst, const Vector<double> &src) const
      {
        wrapped.vmult(dst, src);
      }
    };
  } // namespace

  TimeIntegrationStatistics
  integrate_linear_system(
      const SparseMatrix<double> &mass,
      const DiscreteOperator     &op,
      const TimeSteppingSettings &settings,
      const Vector<double>       &tolerance_weights,
      const double                t0,
      const std::vector<double>  &output_times,
      Vector<double>             &y,
      const std::function<void(
          double, const Vector<double> &, const TimeIntegrationStatistics &)> &observer,
      const IntegrationStart                                                  &start,
      const StageRule                                                          rule)
  {
    if (settings.preconditioner != "ilu" && settings.preconditioner != "direct" &&
        settings.preconditioner != "near-field")
      throw std::logic_error("integrate_linear_system: preconditioner '" +
                             settings.preconditioner +
                             "' is not resolved (FokkerPlanckProblem::time_settings)");
    TimeIntegrationStatistics stats = start.statistics;
    stats.interrupted               = false;
    const double    wall_before     = stats.wall_time_s;
    const Stopwatch stopwatch;
    if (start.observe_start)
      observer(t0, y, stats);
    if (output_times.empty())
      return stats;

    const bool   implicit = settings.method == "implicit";
    const double t_end    = output_times.back();

    using ARKode = dealii::SUNDIALS::ARKode<Vector<double>>;
    ARKode::AdditionalData data(t0,
                                t_end,
                                stats.next_step, // 0: ARKODE estimates it
                                t_end - t0,      // one ARKStepEvolve per segment
                                0.0,             // no minimum step
                                settings.order,
                                10,
                                true, // linear
                                true, // time independent
                                true, // mass time independent
                                3,
                                settings.absolute_tolerance,
                                settings.relative_tolerance);
    ARKode                 ode(data);

    Vector<double> absolute_tolerances(y.size());
    for (unsigned int i = 0; i < y.size(); ++i)
      absolute_tolerances(i) = settings.absolute_tolerance / tolerance_weights(i);
    ode.get_local_tolerances = [&]() -> Vector<double> &
    { return absolute_tolerances; };

    // The mass matrix is well conditioned: SparseLU's solve without
    // iterative refinement is accurate to round-off (the former rule: deal.II's).
    SparseLU                    mass_solver;
    dealii::SparseDirectUMFPACK former_mass_solver;
    // The mass matrix is local: on a jump kernel's wide pattern factorise
    // only its entries on the neighbour pattern (the others are zero).
    SparseMatrix<double> near_mass;
    if (op.near_field() != nullptr)
      restrict_to_pattern(mass, *op.near_field(), near_mass);
    // Products with M too: on the wide pattern each would cost a pass over
    // as many (zero) entries as K has.
    const SparseMatrix<double> &M_local = op.near_field() != nullptr ? near_mass : mass;
    const bool                  former  = rule == StageRule::former;
    if (former)
      former_mass_solver.initialize(M_local);
    else
      mass_solver.initialize(M_local);
    StagePreconditioners shifted(settings.preconditioner == "near-field" ? M_local
                                                                         : mass,
                                 op,
                                 settings.preconditioner,
                                 rule,
                                 stats);
    shifted.restore(stats.preconditioners, stats.current_preconditioner);

    // c = 1^T M (the mass functional) for the mass-preserving correction.
    Vector<double> ones(y.size()), column_sums(y.size());
    ones = 1.0;
    M_local.Tvmult(column_sums, ones);
    const double column_sum_total = column_sums * ones;

    ode.mass_times_vector = [&](double, const Vector<double> &v, Vector<double> &Mv)
    {
      M_local.vmult(Mv, v);
      return 0;
    };
    ode.solve_mass = [&](dealii::SUNDIALS::SundialsOperator<Vector<double>> &,
                         dealii::SUNDIALS::SundialsPreconditioner<Vector<double>> &,
                         Vector<double>       &x,
                         const Vector<double> &b,
                         double)
    {
      if (former)
        former_mass_solver.vmult(x, b);
      else
        mass_solver.vmult(x, b);
      return 0;
    };

    // ARKODE's error weights 1/(rtol |y_i| + atol_i), for the stage solves
    // with an inexact preconditioner (below).
    Vector<double> error_weights(y.size());
#if DEAL_II_SUNDIALS_VERSION_GTE(6, 0, 0)
    struct Context
    {
      SUNContext context = nullptr;
      Context()
      {
        SUNContext_Create(nullptr, &context);
      }
      ~Context()
      {
        SUNContext_Free(&context);
      }
    } vector_context;
    auto y_view =
        dealii::SUNDIALS::internal::make_nvector_view(y, vector_context.context);
    auto weights_view = dealii::SUNDIALS::internal::make_nvector_view(
        error_weights, vector_context.context);
#else
    auto y_view       = dealii::SUNDIALS::internal::make_nvector_view(y);
    auto weights_view = dealii::SUNDIALS::internal::make_nvector_view(error_weights);
#endif

    // An interruption makes ARKODE fail unrecoverably at its next call back.
    const auto apply_op = [&](const Vector<double> &v, Vector<double> &Kv)
    {
      if (interrupt_requested())
        return -1;
      op.vmult(Kv, v);
      ++stats.n_rhs_evaluations;
      return 0;
    };
    if (implicit)
    {
      ode.implicit_function = [&](double, const Vector<double> &v, Vector<double> &f)
      { return apply_op(v, f); };
      ode.jacobian_times_vector = [&](const Vector<double> &v,
                                      Vector<double>       &Jv,
                                      double,
                                      const Vector<double> &,
                                      const Vector<double> &)
      {
        op.vmult(Jv, v);
        return 0;
      };
      // The stage preconditioner is chosen here from ARKODE's current
      // gamma, once per stage solve, not through ARKODE's setup/solve pair.
      ode.solve_linearized_system =
          [&](dealii::SUNDIALS::SundialsOperator<Vector<double>> &A,
              dealii::SUNDIALS::SundialsPreconditioner<Vector<double>> &,
              Vector<double>       &x,
              const Vector<double> &b,
              double)
      {
        if (interrupt_requested())
          return -1;
        ++stats.n_linear_solves;
        x                   = 0;
        const double norm_b = b.l2_norm();
        if (norm_b == 0.0)
          return 0;
        double gamma = 0;
        ARKStepGetCurrentGamma(ode.get_arkode_memory(), &gamma);
        shifted.select(gamma);
        const Stopwatch solve_watch;
        // With the preconditioner built at this gamma the stage solve is
        // exact after an iteration or two, and the residual 1e-10 |b| is
        // met far below it. One built at another gamma leaves GMRES at that
        // residual, and the error it leaves in the far tail (where P is
        // 1e-25 of its peak and so is the absolute tolerance) fails ARKODE's
        // error test (kramers-moyal M = 2: status -3 at t = 4). There
        // GMRES solves the system scaled by ARKODE's error weights W,
        // (W A W^-1)(W x) = W b, preconditioned by W P^-1 W^-1, and stops
        // when the weighted error estimate |W P^-1 r| is 1e-8 in ARKODE's
        // WRMS norm (1 = the error test's limit).
        const bool                          exact = shifted.current_gamma() == gamma;
        dealii::SolverControl               control(200,
                                      exact ? 1e-10 * norm_b
                                                          : 1e-8 * std::sqrt(double(b.size())),
                                      false,
                                      false);
        dealii::SolverGMRES<Vector<double>> gmres(control);
        AsMatrix<dealii::SUNDIALS::SundialsOperator<Vector<double>>> A_wrap{A};
        try
        {
          if (exact)
            gmres.solve(A_wrap, x, b, shifted);
          else
          {
            ARKStepGetErrWeights(ode.get_arkode_memory(), weights_view);
            const Scaled<decltype(A_wrap)>     A_scaled{A_wrap, error_weights};
            const Scaled<StagePreconditioners> P_scaled{shifted, error_weights};
            Vector<double>                     Wb(b), Wx(b.size());
            Wb.scale(error_weights);
            gmres.solve(A_scaled, Wx, Wb, P_scaled);
            for (unsigned int i = 0; i < x.size(); ++i)
              x(i) = Wx(i) / error_weights(i);
          }
        }
        catch (const dealii::SolverControl::NoConvergence &)
        {
          stats.n_krylov_iterations += control.last_step();
          shifted.record(control.last_step());
          stats.linear_solve_time_s += solve_watch.seconds();
          return 1; // recoverable: ARKODE retries with a smaller step
        }
        stats.n_krylov_iterations += control.last_step();
        shifted.record(control.last_step());
        stats.linear_solve_time_s += solve_watch.seconds();
        // Column sums of K vanish (zero-flux boundary), so 1^T (M - gamma K)
        // = 1^T M = c^T: the exact solution has c^T x = 1^T b. Restore that
        // identity, which the Krylov tolerance would only meet to 1e-10, with a
        // correction along the constant vector; the discrete mass then stays
        // at round-off however loose the linear solve.
        const double defect = b.mean_value() * b.size() - (column_sums * x);
        x.add(defect / column_sum_total, ones);
        return 0;
      };
    }
    else
      ode.explicit_function = [&](double, const Vector<double> &v, Vector<double> &f)
      { return apply_op(v, f); };

    // Land exactly on each output time: set ARKODE's stop time per segment.
    std::size_t segment = 0;
    ode.custom_setup    = [&](void *arkode_mem)
    {
      ARKStepSetStopTime(arkode_mem, output_times[segment]);
      ARKStepSetMaxNumSteps(arkode_mem, 1000000);
      // ARKODE's own error text is not for the user: a failure is an
      // interruption or reported in one line below.
      ARKStepSetErrHandlerFn(
          arkode_mem, [](int, const char *, const char *, char *, void *) {}, nullptr);
      if (!implicit)
        ARKStepSetTableNum(arkode_mem,
                           ARKODE_DIRK_NONE,
                           settings.order <= 2   ? ARKODE_HEUN_EULER_2_1_2
                           : settings.order == 3 ? ARKODE_BOGACKI_SHAMPINE_4_2_3
                           : settings.order == 4 ? ARKODE_ZONNEVELD_5_3_4
                           : settings.order == 5 ? ARKODE_DORMAND_PRINCE_7_4_5
                           : settings.order == 6 ? ARKODE_VERNER_8_5_6
                                                 : ARKODE_FEHLBERG_13_7_8);
    };
    // ARKODE restarts at every output time from the step it would try next
    // (its controller history and predictor start afresh), so that the state
    // at an output time determines the rest of the run (time_integrator.h).
    // ARKStepEvolve is called here rather than through deal.II 9.4's
    // solve_ode_incrementally, whose loop only Asserts ARKODE's status (a
    // no-op in release) and so retries a failed step without end; a failure
    // is then either the interruption (the callbacks return -1) or reported.
    double t_start = t0;
    for (segment = 0; segment < output_times.size(); ++segment)
    {
      ode.reset(t_start, stats.next_step, y);
      double    t_reached = t_start;
      const int status    = ARKStepEvolve(ode.get_arkode_memory(),
                                       output_times[segment],
                                       y_view,
                                       &t_reached,
                                       ARK_NORMAL);
      // A segment during which the flag was set is discarded whatever ARKODE
      // returned: a callback's -1 may have been taken as a recoverable
      // failure and the step retried, so the state would no longer be the
      // uninterrupted run's (interrupt/signal_evolve_M100 caught a row at
      // 1e-4 off). The run stops at the last output time.
      if (interrupt_requested())
      {
        stats.interrupted = true;
        stats.wall_time_s = wall_before + stopwatch.seconds();
        return stats;
      }
      if (status < 0)
        throw std::runtime_error(
            "the time integration (ARKODE) failed with status " +
            std::to_string(status) + " at t = " + std::to_string(t_reached) +
            " relaxation times; tighten or loosen Time stepping/Relative tolerance, "
            "or try Time stepping/Method = implicit");
      long   n = 0;
      double h = 0;
      ARKStepGetNumSteps(ode.get_arkode_memory(), &n);
      ARKStepGetCurrentStep(ode.get_arkode_memory(), &h);
      stats.n_steps += n;
      stats.next_step = h;
      shifted.save(stats);
      stats.wall_time_s = wall_before + stopwatch.seconds();
      t_start           = output_times[segment];
      observer(output_times[segment], y, stats);
    }

    return stats;
  }
} // namespace granbath
