#pragma once
// The iterative stationary solve of a local operator (docs/benchmarks.md,
// "Three dimensions: the FE solve"): GMRES (PETSc) on the pinned operator,
// preconditioned by BoomerAMG (hypre) or ILU(0), through deal.II's PETSc
// wrappers. A sparse LU of a 3D operator fills like n^(4/3) (5 GB per
// factorisation at 185193 dofs, Q4); this holds the operator twice more
// (PETSc's copy and hypre's, or the ILU factor) and an AMG hierarchy,
// memory that grows like the operator's (2.2 GB in all at that Q4 mesh).
//
// Two preconditioners, chosen by the unknown (FokkerPlanckProblem::
// constrained_solve), measured on the 3D Langevin operator (docs/
// benchmarks.md): BoomerAMG for a ratio unknown h = P/w, whose null vector
// is near the constant that classical AMG's interpolation reproduces (14-19
// iterations at Q2-Q4), where ILU(0) breaks down on the far field's
// pivots (w ~ 1e-14 of its peak); ILU(0) for the density unknown, whose null
// vector P spans those 14 decades: AMG stalls there at a relative residual
// of 6.6e-3 in 3D, ILU(0) converges in 27-33 iterations.
//
// The matrix is K with one row replaced by the unit row (the stationary
// solve's pin). K is negative semi-definite (its diffusion), and AMG's
// smoothers and coarsening expect a positive diagonal: the solver holds
// D K_pinned with D = -1 except at the pinned row, and solves D A x = D b.
// Right preconditioning, so that the residual GMRES checks is that of the
// system itself, not the preconditioned one.
// PETSc is initialised on first use where deal.II has not (a run outside
// mpirun, the unit tests), and finalised at exit.

#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <memory>

namespace granbath
{
  class IterativeSolver
  {
  public:
    enum class Preconditioner
    {
      amg, ///< BoomerAMG (hypre): for the ratio unknowns
      ilu  ///< ILU(0) (PETSc): for the density unknown
    };

    IterativeSolver();
    ~IterativeSolver();
    IterativeSolver(const IterativeSolver &) = delete;
    IterativeSolver &
    operator=(const IterativeSolver &) = delete;

    /// Copy \p matrix with row \p pinned_row replaced by the unit row into
    /// PETSc and build \p preconditioner. Solves stop at a residual of
    /// \p relative_tolerance times the right-hand side's norm.
    void
    initialize(const dealii::SparseMatrix<double> &matrix,
               unsigned int                        pinned_row,
               double                              relative_tolerance,
               Preconditioner                      preconditioner);
    /// x = A^{-1} b, A the pinned matrix; throws std::runtime_error naming
    /// the iterations and the residual reached if GMRES does not converge
    /// (or breaks down).
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;
    /// GMRES iterations of the last vmult.
    unsigned int
    last_iterations() const
    {
      return iterations;
    }

  private:
    struct Implementation;
    std::unique_ptr<Implementation> implementation;
    unsigned int                    pinned     = 0;
    double                          tolerance  = 0;
    mutable unsigned int            iterations = 0;
  };
} // namespace granbath
