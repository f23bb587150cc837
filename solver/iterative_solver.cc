#include "iterative_solver.h"

#include <deal.II/lac/petsc_precondition.h>
#include <deal.II/lac/petsc_solver.h>
#include <deal.II/lac/petsc_sparse_matrix.h>
#include <deal.II/lac/petsc_vector.h>
#include <deal.II/lac/solver_control.h>

#include <petscsys.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// GMRES's restart length: the 3D Langevin operators converge in far
    /// fewer iterations (docs/benchmarks.md), so GMRES never restarts there.
    constexpr unsigned int gmres_restart  = 100;
    constexpr unsigned int max_iterations = 1000;

    void
    finalize_petsc()
    {
      PetscFinalize();
    }

    /// PETSc (and with it MPI) initialised once per process. Under mpirun
    /// deal.II's MPI_InitFinalize has done it (app/parallel.h); elsewhere
    /// this does, without PETSc's signal handlers (granbath's interrupt
    /// handling owns SIGINT and SIGTERM: kernels/interrupt.h), as deal.II's
    /// own initialisation removes them too.
    void
    ensure_petsc()
    {
      PetscBool initialised = PETSC_FALSE;
      PetscInitialized(&initialised);
      if (initialised)
        return;
      if (PetscInitializeNoArguments() != 0)
        throw std::runtime_error("PETSc failed to initialise");
      PetscPopSignalHandler();
      std::atexit(finalize_petsc);
    }

    /// BoomerAMG's options the deal.II 9.4 wrapper does not expose, set in
    /// PETSc's options database before the preconditioner reads it: HMIS
    /// coarsening with extended+i interpolation of at most 4 entries per row
    /// (hypre's advice for 3D problems, whose Falgout coarse grids grow
    /// dense on the Q_p operators' wide stencils).
    void
    set_amg_options()
    {
      // PETSC_OPTIONS in the environment, read at PetscInitialize, wins.
      const auto set_default = [](const char *name, const char *value)
      {
        PetscBool set = PETSC_FALSE;
        PetscOptionsHasName(nullptr, nullptr, name, &set);
        if (!set)
          PetscOptionsSetValue(nullptr, name, value);
      };
      set_default("-pc_hypre_boomeramg_coarsen_type", "HMIS");
      set_default("-pc_hypre_boomeramg_interp_type", "ext+i");
      set_default("-pc_hypre_boomeramg_P_max", "4");
    }
  } // namespace

  struct IterativeSolver::Implementation
  {
    PETScWrappers::SparseMatrix                      matrix;
    std::unique_ptr<PETScWrappers::PreconditionBase> preconditioner;
  };

  IterativeSolver::IterativeSolver()  = default;
  IterativeSolver::~IterativeSolver() = default;

  void
  IterativeSolver::initialize(const SparseMatrix<double> &A,
                              const unsigned int          pinned_row,
                              const double                relative_tolerance,
                              const Preconditioner        preconditioner)
  {
    ensure_petsc();
    pinned         = pinned_row;
    tolerance      = relative_tolerance;
    implementation = std::make_unique<Implementation>();
    auto &matrix   = implementation->matrix;
    matrix.reinit(A.get_sparsity_pattern());
    std::vector<PETScWrappers::MatrixBase::size_type> columns;
    std::vector<PetscScalar>                          values;
    for (unsigned int row = 0; row < A.m(); ++row)
    {
      columns.clear();
      values.clear();
      for (auto it = A.begin(row); it != A.end(row); ++it)
      {
        columns.push_back(it->column());
        values.push_back(row == pinned ? (it->column() == pinned ? 1.0 : 0.0)
                                       : -it->value());
      }
      matrix.set(row, columns.size(), columns.data(), values.data());
    }
    matrix.compress(VectorOperation::insert);

    if (preconditioner == Preconditioner::ilu)
    {
      auto ilu = std::make_unique<PETScWrappers::PreconditionILU>();
      ilu->initialize(matrix);
      implementation->preconditioner = std::move(ilu);
      return;
    }
    set_amg_options();
    PETScWrappers::PreconditionBoomerAMG::AdditionalData data;
    data.symmetric_operator = false;
    // 0.5 rather than 0.25: hypre's advice for 3D operators.
    data.strong_threshold = 0.5;
    auto amg              = std::make_unique<PETScWrappers::PreconditionBoomerAMG>();
    amg->initialize(matrix, data);
    implementation->preconditioner = std::move(amg);
  }

  void
  IterativeSolver::vmult(Vector<double> &x, const Vector<double> &b) const
  {
    // D A x = D b: the sign of every row but the pinned one flipped.
    Vector<double> flipped(b);
    for (unsigned int i = 0; i < flipped.size(); ++i)
      if (i != pinned)
        flipped(i) = -flipped(i);
    const unsigned int         n = b.size();
    PETScWrappers::MPI::Vector rhs(MPI_COMM_SELF, flipped, n);
    PETScWrappers::MPI::Vector solution(MPI_COMM_SELF, n, n);
    const double               target = tolerance * b.l2_norm();
    SolverControl              control(max_iterations, target, false, false);
    PETScWrappers::SolverGMRES gmres(
        control,
        MPI_COMM_SELF,
        PETScWrappers::SolverGMRES::AdditionalData(gmres_restart, true));
    try
    {
      gmres.solve(
          implementation->matrix, solution, rhs, *implementation->preconditioner);
    }
    catch (const SolverControl::NoConvergence &e)
    {
      // A breakdown (a zero pivot, a NaN) ends before any step counts.
      char text[240];
      std::snprintf(text,
                    sizeof text,
                    "the iterative stationary solve (GMRES) did not reach the "
                    "relative residual %.3g: %.3g after %d iterations; set "
                    "Discretization/Stationary solver = direct",
                    tolerance,
                    e.last_residual / b.l2_norm(),
                    static_cast<int>(e.last_step));
      throw std::runtime_error(text);
    }
    iterations = control.last_step();
    x.reinit(n, true);
    const PetscScalar *entries = nullptr;
    VecGetArrayRead(solution, &entries);
    std::copy(entries, entries + n, x.begin());
    VecRestoreArrayRead(solution, &entries);
  }
} // namespace granbath
