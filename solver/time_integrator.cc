#include "time_integrator.h"

#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/solver_gmres.h>
#include <deal.II/lac/sparse_ilu.h>
#include <deal.II/sundials/arkode.h>
#include <deal.II/sundials/n_vector.h>
#include <deal.II/sundials/n_vector.templates.h>

#include <arkode/arkode_arkstep.h>

#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>
#include <solver/resources.h>
#include <solver/sparse_cholesky.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace granbath
{
  using dealii::SparseMatrix;
  using dealii::Vector;

  namespace
  {
    /// Preconditioner for M - gamma K (ILU(0) of M - gamma S, the exact
    /// direct solve of M - gamma K, or the direct solve of its near field:
    /// the entries on the mesh's neighbour pattern plus the low-rank part).
    /// ILU and near field: rebuilt only when gamma drifts by more than 20%
    /// (GMRES absorbs the rest). Direct: the answer is taken as it is when
    /// it is exact, so a factorisation serves only its own gamma; the last
    /// few are kept, since the steps aligned on the output times
    /// (AlignedSteps) come back to the same few gammas. \p mass_matrix is on
    /// the pattern the factorisation uses (the near field's for near-field).
    class ShiftedFactorization
    {
    public:
      ShiftedFactorization(const SparseMatrix<double>                &mass_matrix,
                           const DiscreteOperator                    &discrete_operator,
                           const TimeSteppingSettings::Preconditioner kind,
                           TimeIntegrationStatistics                 &statistics)
          : mass(mass_matrix), op(discrete_operator),
            use_ilu(kind == TimeSteppingSettings::Preconditioner::ilu),
            near_field(kind == TimeSteppingSettings::Preconditioner::near_field),
            stats(statistics)
      {
        if (near_field)
        {
          if (op.near_field() == nullptr)
            throw std::logic_error("near-field preconditioner for an operator without "
                                   "a near field");
          restrict_to_pattern(op.sparse(), *op.near_field(), near_op);
        }
      }

      void
      ensure(const double gamma)
      {
        if (current != nullptr)
        {
          const double window = exact() ? 1e-9 : 0.2;
          if (std::abs(gamma / current->gamma - 1.0) <= window)
            return;
        }
        if (exact())
          for (auto &slot : slots)
            if (slot.gamma > 0 && std::abs(gamma / slot.gamma - 1.0) <= 1e-9)
            {
              use(slot);
              return;
            }
        const Stopwatch watch;
        factorize(gamma);
        ++stats.n_factorizations;
        stats.factorization_time_s += watch.seconds();
      }

      /// The factorisation an earlier run had at \p gamma, re-created (not
      /// counted: the earlier run counted it).
      void
      restore(const double gamma)
      {
        if (gamma > 0)
          factorize(gamma);
      }

      double
      gamma() const
      {
        return current != nullptr ? current->gamma : -1.0;
      }

      void
      vmult(Vector<double> &dst, const Vector<double> &src) const
      {
        if (use_ilu)
          ilu.vmult(dst, src);
        else
          current->solver.vmult(dst, src);
      }

    private:
      struct Slot
      {
        double       gamma     = -1.0;
        unsigned int last_used = 0;
        DirectSolver solver;
      };

      bool
      exact() const
      {
        return !use_ilu && !near_field;
      }

      void
      use(Slot &slot)
      {
        slot.last_used = ++clock;
        current        = &slot;
      }

      void
      factorize(const double gamma)
      {
        shifted.reinit(mass.get_sparsity_pattern());
        shifted.copy_from(mass);
        shifted.add(-gamma, near_field ? near_op : op.sparse());
        // The least recently used slot (one slot unless exact()).
        Slot *slot = &slots[0];
        if (exact())
          for (auto &s : slots)
            if (s.last_used < slot->last_used)
              slot = &s;
        if (use_ilu)
          ilu.initialize(shifted);
        else
          // The factorisation preconditions GMRES, which checks the residual:
          // no iterative refinement; every stage matrix is on one pattern.
          slot->solver.initialize(
              shifted, op.low_rank().scaled(-gamma), SparseLU::Refinement::none, true);
        slot->gamma = gamma;
        use(*slot);
      }

      const SparseMatrix<double> &mass;
      const DiscreteOperator     &op;
      const bool                  use_ilu, near_field;
      TimeIntegrationStatistics  &stats;
      SparseMatrix<double>        near_op; ///< S on the near field (near-field only)
      SparseMatrix<double>        shifted;
      std::array<Slot, kept_stage_factorizations> slots;
      Slot                                       *current = nullptr;
      unsigned int                                clock   = 0;
      dealii::SparseILU<double>                   ilu;
    };

    /// The step-size controller (the I controller with full gain, or
    /// ARKODE's default PID; ARKODE's safety factor and step-keeping bounds
    /// reproduced) with the steps aligned on the output times: when the next output
    /// time is at most four proposed steps away, the rest of the segment is cut into
    /// equal steps no longer than the proposal. ARKODE's own stop time would instead
    /// take the proposal and then a short last step with a gamma of its own, and so one
    /// more factorisation per output time; aligned, the steps of equal segments repeat
    /// the same few gammas (docs/benchmarks.md, "Stage solves").
    struct AlignedSteps
    {
      const std::vector<double> *output_times = nullptr;
      bool                       align        = true;
      bool                       pid          = true; ///< else the I controller
      double                     max_step     = 0;    ///< 0: none
      static constexpr double    safety       = 0.96;

      static int
      adapt(N_Vector,
            realtype  t,
            realtype  h1,
            realtype  h2,
            realtype  h3,
            realtype  e1,
            realtype  e2,
            realtype  e3,
            int       q,
            int       p,
            realtype *h_new,
            void     *data)
      {
        (void)h2;
        (void)h3;
        (void)q;
        const auto &self = *static_cast<const AlignedSteps *>(data);
        // ARKODE 6.4's defaults (arkode_impl.h): PID with k1 = 0.58,
        // k2 = 0.21, k3 = 0.1 on the embedding's order p, safety 0.96, the
        // step kept unless it would change by a factor outside [1, 1.5).
        // controller = i: the elementary controller with full gain,
        // h1 e1^(-1/(p+1)) (the embedding's error goes like h^(p+1)); it
        // ramps up from the tiny first step in fewer steps than the PID,
        // whose gains are below 1 (docs/benchmarks.md, "Step controller").
        const double k    = p;
        const double tiny = 1e-10;
        double       h    = self.pid ? h1 * std::pow(std::max(e1, tiny), -0.58 / k) *
                                  std::pow(std::max(e2, tiny), 0.21 / k) *
                                  std::pow(std::max(e3, tiny), -0.1 / k)
                                     : h1 * std::pow(std::max(e1, tiny), -1.0 / (k + 1));
        h *= safety;
        if (h > h1 * (1.0 - 1e-6) && h < 1.5 * h1 * (1.0 + 1e-6))
          h = h1;
        // Time stepping/Maximum step, before the alignment (ARKODE would
        // cut an aligned step to it afterwards).
        if (self.max_step > 0)
          h = std::min(h, self.max_step);
        if (self.align && h > 0)
        {
          const auto  &times = *self.output_times;
          const double fuzz  = 1e-10 * std::max(std::abs(t), std::abs(h1));
          const auto   next  = std::upper_bound(times.begin(), times.end(), t + fuzz);
          if (next != times.end())
          {
            const double rest = *next - t;
            if (rest <= 4.0 * h)
              h = rest / std::ceil(rest / h * (1.0 - 1e-12));
          }
        }
        // ARKODE multiplies the answer by its safety factor (which cannot be
        // set to 1: ARKStepSetSafetyFactor takes values >= 1 for its default).
        *h_new = h / safety;
        return 0;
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

  std::string
  failure_message(const TimeSteppingSettings &settings,
                  const int                   status,
                  const double                t,
                  const double                last_step)
  {
    std::ostringstream m;
    m << std::setprecision(6) << "the time integration (ARKODE) failed with status "
      << status
      << (status == ARK_ERR_FAILURE     ? " (repeated error-test failures)"
          : status == ARK_CONV_FAILURE  ? " (repeated stage-solve failures)"
          : status == ARK_TOO_MUCH_WORK ? " (1e6 steps in one output interval)"
                                        : "")
      << " at t = " << t << " relaxation times (last step " << std::setprecision(3)
      << last_step << "); ";
    // Only changes that differ from what the run used.
    std::vector<std::string> advice;
    if (settings.absolute_tolerance < min_absolute_tolerance)
    {
      std::ostringstream a;
      a << "raise Time stepping/Absolute tolerance = " << settings.absolute_tolerance
        << " to " << min_absolute_tolerance
        << " or more (below it the error test sees the stage solves' round-off)";
      advice.push_back(a.str());
    }
    if (settings.method != TimeSteppingSettings::Method::implicit)
      advice.push_back("set Time stepping/Method = implicit");
    else if (settings.preconditioner == TimeSteppingSettings::Preconditioner::ilu &&
             status != ARK_ERR_FAILURE)
      advice.push_back("set Time stepping/Preconditioner = direct");
    if (status == ARK_ERR_FAILURE || status == ARK_CONV_FAILURE)
    {
      std::ostringstream a;
      const double       cap = settings.max_step > 0 ? settings.max_step : last_step;
      a << "lower Time stepping/Maximum step";
      if (settings.max_step > 0)
        a << " = " << settings.max_step;
      a << " (e.g. to " << std::setprecision(2) << cap / 4 << ")";
      advice.push_back(a.str());
    }
    if (status == ARK_TOO_MUCH_WORK &&
        settings.method == TimeSteppingSettings::Method::implicit)
    {
      std::ostringstream a;
      a << "loosen Time stepping/Relative tolerance = " << settings.relative_tolerance;
      advice.push_back(a.str());
    }
    if (advice.empty())
      advice.push_back(
          "report the scene: no setting of Time stepping is known to help");
    for (std::size_t i = 0; i < advice.size(); ++i)
      m << (i == 0 ? "" : ", or ") << advice[i];
    return m.str();
  }

  namespace
  {
    using ARKode           = dealii::SUNDIALS::ARKode<Vector<double>>;
    using SundialsOperator = dealii::SUNDIALS::SundialsOperator<Vector<double>>;
    using SundialsPreconditioner =
        dealii::SUNDIALS::SundialsPreconditioner<Vector<double>>;

    /// 'auto' is the problem's to resolve, from the effects' properties.
    void
    check_preconditioner_resolved(const TimeSteppingSettings &settings)
    {
      if (settings.preconditioner == TimeSteppingSettings::Preconditioner::automatic)
        throw std::logic_error(
            "integrate_linear_system: preconditioner 'auto' is not resolved "
            "(FokkerPlanckProblem::time_settings)");
    }

    /// ARKODE's settings for M y' = K y from \p t0 to \p t_end, starting with
    /// the step \p first_step.
    ARKode::AdditionalData
    arkode_data(const TimeSteppingSettings &settings,
                const double                t0,
                const double                t_end,
                const double                first_step)
    {
      return ARKode::AdditionalData(t0,
                                    t_end,
                                    first_step, // 0: ARKODE estimates it
                                    t_end - t0, // one ARKStepEvolve per segment
                                    0.0,        // no minimum step
                                    settings.order,
                                    10,
                                    true, // linear
                                    true, // time independent
                                    true, // mass time independent
                                    3,
                                    settings.absolute_tolerance,
                                    settings.relative_tolerance);
    }

    /// ARKODE's absolute tolerance per unknown, atol / w_i: the error test
    /// then acts on P = w h rather than on h.
    Vector<double>
    local_tolerances(const TimeSteppingSettings &settings,
                     const Vector<double>       &tolerance_weights,
                     const unsigned int          n)
    {
      Vector<double> absolute_tolerances(n);
      for (unsigned int i = 0; i < n; ++i)
        absolute_tolerances(i) = settings.absolute_tolerance / tolerance_weights(i);
      return absolute_tolerances;
    }

    /// The mass matrix as the integrator uses it, its factorisation, and
    /// c = 1^T M (the mass functional) for the mass-preserving correction.
    class LocalMass
    {
    public:
      LocalMass(const SparseMatrix<double> &mass, const DiscreteOperator &op)
          : local(op.near_field() != nullptr ? &near_mass : &mass)
      {
        // The mass matrix is local: on a jump kernel's wide pattern factorise
        // only its entries on the neighbour pattern (the others are zero).
        // Products with M too: on the wide pattern each would cost a pass over
        // as many (zero) entries as K has.
        if (op.near_field() != nullptr)
          restrict_to_pattern(mass, *op.near_field(), near_mass);
        // The mass matrix is symmetric positive definite and well conditioned:
        // its Cholesky factorisation (CHOLMOD; the LU without refinement if it
        // were not) solves in about a third of the LU's time.
        solver.initialize(*local);
        ones.reinit(local->m());
        column_sums.reinit(local->m());
        ones = 1.0;
        local->Tvmult(column_sums, ones);
        column_sum_total = column_sums * ones;
      }
      LocalMass(const LocalMass &) = delete;
      LocalMass &
      operator=(const LocalMass &) = delete;

      /// M on the neighbour pattern for a jump kernel, else M itself.
      const SparseMatrix<double> &
      matrix() const
      {
        return *local;
      }

      void
      vmult(Vector<double> &Mv, const Vector<double> &v) const
      {
        local->vmult(Mv, v);
      }

      void
      solve(Vector<double>            &x,
            const Vector<double>      &b,
            TimeIntegrationStatistics &stats) const
      {
        const Stopwatch watch;
        solver.vmult(x, b);
        ++stats.n_mass_solves;
        stats.mass_solve_time_s += watch.seconds();
      }

      /// Column sums of K vanish (zero-flux boundary), so 1^T (M - gamma K)
      /// = 1^T M = c^T: the exact solution has c^T x = 1^T b. Restore that
      /// identity, which the Krylov tolerance would only meet to 1e-10, with a
      /// correction along the constant vector; the discrete mass then stays
      /// at round-off however loose the linear solve.
      void
      restore_mass(const Vector<double> &b, Vector<double> &x) const
      {
        const double defect = b.mean_value() * b.size() - (column_sums * x);
        x.add(defect / column_sum_total, ones);
      }

    private:
      SparseMatrix<double>        near_mass;
      const SparseMatrix<double> *local;
      SparseCholesky              solver;
      Vector<double>              ones, column_sums;
      double                      column_sum_total = 0;
    };

    /// K v for ARKODE. An interruption makes ARKODE fail unrecoverably at its
    /// next call back.
    int
    apply_operator(const DiscreteOperator    &op,
                   const Vector<double>      &v,
                   Vector<double>            &Kv,
                   TimeIntegrationStatistics &stats)
    {
      if (interrupt_requested())
        return -1;
      op.vmult(Kv, v);
      ++stats.n_rhs_evaluations;
      return 0;
    }

    /// The implicit stages' linear solves (M - gamma K) x = b, GMRES with
    /// ARKODE's operator A and preconditioner P. With a factorisation of
    /// M - gamma0 K (direct; near-field: of its near field) its answer is the
    /// first guess. When gamma0 is ARKODE's gamma and the factorisation exact
    /// (direct), one residual check then takes the place of GMRES's two
    /// applications of it (docs/benchmarks.md, "Stage solves").
    class StageSolver
    {
    public:
      StageSolver(const LocalMass           &local_mass,
                  const bool                 factorisation_first,
                  TimeIntegrationStatistics &statistics)
          : mass(local_mass), direct_first(factorisation_first),
            residual(local_mass.matrix().m()), stats(statistics)
      {
      }

      /// ARKODE's status: 0, 1 (recoverable: ARKODE retries with a smaller
      /// step) or -1 (interrupted).
      int
      solve(SundialsOperator       &A,
            SundialsPreconditioner &P,
            Vector<double>         &x,
            const Vector<double>   &b)
      {
        if (interrupt_requested())
          return -1;
        ++stats.n_linear_solves;
        const Stopwatch watch;
        // The factorisations' own time is counted apart (ensure()).
        const double factorization_before = stats.factorization_time_s;
        const auto   count_time           = [&]()
        {
          stats.linear_solve_time_s +=
              watch.seconds() - (stats.factorization_time_s - factorization_before);
        };
        x                   = 0;
        const double norm_b = b.l2_norm();
        if (norm_b == 0.0)
          return 0;
        AsMatrix<SundialsOperator>       A_wrap{A};
        AsMatrix<SundialsPreconditioner> P_wrap{P};
        if (direct_first)
        {
          P_wrap.vmult(x, b);
          A_wrap.vmult(residual, x);
          residual.sadd(-1.0, 1.0, b);
          if (residual.l2_norm() <= 1e-10 * norm_b)
          {
            mass.restore_mass(b, x);
            count_time();
            return 0;
          }
        }
        dealii::SolverControl               control(200, 1e-10 * norm_b, false, false);
        dealii::SolverGMRES<Vector<double>> gmres(control);
        try
        {
          gmres.solve(A_wrap, x, b, P_wrap);
        }
        catch (const dealii::SolverControl::NoConvergence &)
        {
          stats.n_krylov_iterations += control.last_step();
          count_time();
          return 1;
        }
        stats.n_krylov_iterations += control.last_step();
        mass.restore_mass(b, x);
        count_time();
        return 0;
      }

    private:
      const LocalMass           &mass;
      const bool                 direct_first;
      Vector<double>             residual;
      TimeIntegrationStatistics &stats;
    };

    /// The products and solves with M.
    void
    connect_mass(ARKode &ode, const LocalMass &mass, TimeIntegrationStatistics &stats)
    {
      ode.mass_times_vector =
          [&mass](double, const Vector<double> &v, Vector<double> &Mv)
      {
        mass.vmult(Mv, v);
        return 0;
      };
      ode.solve_mass = [&mass, &stats](SundialsOperator &,
                                       SundialsPreconditioner &,
                                       Vector<double>       &x,
                                       const Vector<double> &b,
                                       double)
      {
        mass.solve(x, b, stats);
        return 0;
      };
    }

    /// The implicit method: K as the implicit function and its Jacobian, the
    /// shifted factorisation as the preconditioner, the stage solves.
    void
    connect_implicit(ARKode                    &ode,
                     const DiscreteOperator    &op,
                     ShiftedFactorization      &shifted,
                     StageSolver               &stage_solver,
                     TimeIntegrationStatistics &stats)
    {
      ode.implicit_function =
          [&op, &stats](double, const Vector<double> &v, Vector<double> &f)
      { return apply_operator(op, v, f, stats); };
      ode.jacobian_times_vector = [&op](const Vector<double> &v,
                                        Vector<double>       &Jv,
                                        double,
                                        const Vector<double> &,
                                        const Vector<double> &)
      {
        op.vmult(Jv, v);
        return 0;
      };
      ode.jacobian_preconditioner_setup = [&shifted](double,
                                                     const Vector<double> &,
                                                     const Vector<double> &,
                                                     int,
                                                     int   &jcur,
                                                     double gamma)
      {
        shifted.ensure(gamma);
        jcur = 1;
        return 0;
      };
      ode.jacobian_preconditioner_solve = [&shifted](double,
                                                     const Vector<double> &,
                                                     const Vector<double> &,
                                                     const Vector<double> &r,
                                                     Vector<double>       &z,
                                                     double                gamma,
                                                     double,
                                                     int)
      {
        shifted.ensure(gamma);
        shifted.vmult(z, r);
        return 0;
      };
      ode.solve_linearized_system = [&stage_solver](SundialsOperator       &A,
                                                    SundialsPreconditioner &P,
                                                    Vector<double>         &x,
                                                    const Vector<double>   &b,
                                                    double)
      { return stage_solver.solve(A, P, x, b); };
    }

    AlignedSteps
    aligned_steps_for(const TimeSteppingSettings &settings,
                      const std::vector<double>  &output_times)
    {
      AlignedSteps aligned_steps;
      aligned_steps.output_times = &output_times;
      aligned_steps.align        = settings.align_steps;
      aligned_steps.pid =
          settings.step_controller == TimeSteppingSettings::StepController::pid;
      aligned_steps.max_step = settings.max_step;
      return aligned_steps;
    }

    /// ARKODE's setup at the start of a segment that ends at \p stop_time.
    void
    setup_segment(void                       *arkode_mem,
                  const TimeSteppingSettings &settings,
                  const double                stop_time,
                  AlignedSteps               &aligned_steps)
    {
      ARKStepSetStopTime(arkode_mem, stop_time);
      ARKStepSetMaxNumSteps(arkode_mem, 1000000);
      // ARKODE's own error text is not for the user: a failure is an
      // interruption or reported in one line (evolve_segment).
      ARKStepSetErrHandlerFn(
          arkode_mem, [](int, const char *, const char *, char *, void *) {}, nullptr);
      // ARKODE's controller, reproduced, with the steps aligned on the
      // output times; the step-keeping bounds are AlignedSteps' own.
      ARKStepSetAdaptivityFn(arkode_mem, &AlignedSteps::adapt, &aligned_steps);
      ARKStepSetFixedStepBounds(arkode_mem, 1.0, 1.0);
      if (settings.max_step > 0)
        ARKStepSetMaxStep(arkode_mem, settings.max_step);
      if (settings.method != TimeSteppingSettings::Method::implicit)
        ARKStepSetTableNum(arkode_mem,
                           ARKODE_DIRK_NONE,
                           settings.order <= 2   ? ARKODE_HEUN_EULER_2_1_2
                           : settings.order == 3 ? ARKODE_BOGACKI_SHAMPINE_4_2_3
                           : settings.order == 4 ? ARKODE_ZONNEVELD_5_3_4
                           : settings.order == 5 ? ARKODE_DORMAND_PRINCE_7_4_5
                           : settings.order == 6 ? ARKODE_VERNER_8_5_6
                                                 : ARKODE_FEHLBERG_13_7_8);
    }

    /// An N_Vector view of the state for ARKStepEvolve, with the SUNDIALS
    /// context it needs (SUNDIALS 6 and later).
    class StateView
    {
    public:
      explicit StateView(Vector<double> &y)
#if DEAL_II_SUNDIALS_VERSION_GTE(6, 0, 0)
          : view(dealii::SUNDIALS::internal::make_nvector_view(y,
                                                               vector_context.context))
#else
          : view(dealii::SUNDIALS::internal::make_nvector_view(y))
#endif
      {
      }

      operator N_Vector() const
      {
        return view;
      }

    private:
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
#endif
      dealii::SUNDIALS::internal::NVectorView<Vector<double>> view;
    };

    /// One output segment, \p t_start to \p t_stop, from the step ARKODE
    /// would try next (stats.next_step). False: interrupted, the segment
    /// discarded; a failure throws.
    bool
    evolve_segment(ARKode                     &ode,
                   const StateView            &y_view,
                   Vector<double>             &y,
                   const double                t_start,
                   const double                t_stop,
                   const TimeSteppingSettings &settings,
                   TimeIntegrationStatistics  &stats)
    {
      ode.reset(t_start, stats.next_step, y);
      double    t_reached = t_start;
      const int status    = ARKStepEvolve(
          ode.get_arkode_memory(), t_stop, y_view, &t_reached, ARK_NORMAL);
      // A segment during which the flag was set is discarded whatever ARKODE
      // returned: a callback's -1 may have been taken as a recoverable
      // failure and the step retried, so the state would no longer be the
      // uninterrupted run's (interrupt/signal_evolve_M100 caught a row at
      // 1e-4 off). The run stops at the last output time.
      if (interrupt_requested())
        return false;
      if (status < 0)
      {
        double h_last = 0;
        ARKStepGetLastStep(ode.get_arkode_memory(), &h_last);
        throw std::runtime_error(failure_message(settings, status, t_reached, h_last));
      }
      long   n = 0;
      double h = 0;
      ARKStepGetNumSteps(ode.get_arkode_memory(), &n);
      ARKStepGetCurrentStep(ode.get_arkode_memory(), &h);
      stats.n_steps += n;
      stats.next_step = h;
      return true;
    }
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
      const IntegrationStart                                                  &start)
  {
    check_preconditioner_resolved(settings);
    TimeIntegrationStatistics stats = start.statistics;
    stats.interrupted               = false;
    const double    wall_before     = stats.wall_time_s;
    const Stopwatch stopwatch;
    if (start.observe_start)
      observer(t0, y, stats);
    if (output_times.empty())
      return stats;

    ARKode         ode(arkode_data(settings, t0, output_times.back(), stats.next_step));
    Vector<double> absolute_tolerances =
        local_tolerances(settings, tolerance_weights, y.size());
    ode.get_local_tolerances = [&]() -> Vector<double> &
    { return absolute_tolerances; };

    const LocalMass      local_mass(mass, op);
    ShiftedFactorization shifted(
        settings.preconditioner == TimeSteppingSettings::Preconditioner::near_field
            ? local_mass.matrix()
            : mass,
        op,
        settings.preconditioner,
        stats);
    shifted.restore(stats.factorized_gamma);
    connect_mass(ode, local_mass, stats);
    StageSolver stage_solver(local_mass,
                             settings.preconditioner !=
                                 TimeSteppingSettings::Preconditioner::ilu,
                             stats);
    if (settings.method == TimeSteppingSettings::Method::implicit)
      connect_implicit(ode, op, shifted, stage_solver, stats);
    else
      ode.explicit_function = [&](double, const Vector<double> &v, Vector<double> &f)
      { return apply_operator(op, v, f, stats); };

    // Land exactly on each output time: set ARKODE's stop time per segment.
    std::size_t  segment       = 0;
    AlignedSteps aligned_steps = aligned_steps_for(settings, output_times);
    ode.custom_setup           = [&](void *arkode_mem)
    { setup_segment(arkode_mem, settings, output_times[segment], aligned_steps); };

    // ARKODE restarts at every output time from the step it would try next
    // (its controller history and predictor start afresh), so that the state
    // at an output time determines the rest of the run (time_integrator.h).
    // ARKStepEvolve is called here rather than through deal.II 9.4's
    // solve_ode_incrementally, whose loop only Asserts ARKODE's status (a
    // no-op in release) and so retries a failed step without end; a failure
    // is then either the interruption (the callbacks return -1) or reported.
    const StateView y_view(y);
    double          t_start = t0;
    for (segment = 0; segment < output_times.size(); ++segment)
    {
      if (!evolve_segment(
              ode, y_view, y, t_start, output_times[segment], settings, stats))
      {
        stats.interrupted = true;
        stats.wall_time_s = wall_before + stopwatch.seconds();
        return stats;
      }
      stats.factorized_gamma = shifted.gamma();
      stats.wall_time_s      = wall_before + stopwatch.seconds();
      t_start                = output_times[segment];
      observer(output_times[segment], y, stats);
    }
    return stats;
  }
} // namespace granbath
