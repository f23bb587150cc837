#pragma once
// A sparse LU factorisation (UMFPACK) for preconditioning: the time
// integrator refactorises M - gamma K at new gamma on one fixed pattern, and
// applies the factors inside GMRES, which corrects whatever the solve leaves.
// Against deal.II's SparseDirectUMFPACK (which DirectSolver keeps, for the
// exact solves): the symbolic analysis (fill-reducing ordering) is done once
// per pattern and reused by every numeric factorisation, the solve does no
// iterative refinement (UMFPACK's default of up to two refinement steps, each
// a product with A and a second solve, would double or triple every
// preconditioner application), and the solve workspace is allocated once.

#include <fe/discrete_operator.h>

#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <memory>
#include <vector>

namespace granbath
{
  /// The fill-reducing ordering (UMFPACK's symbolic analysis) of one
  /// sparsity pattern, computed from one matrix on it and shared by every
  /// SparseLU factorisation on that pattern. Which matrix is the caller's
  /// choice, and should not depend on the run's history: the time
  /// integrator's is M - K (fe/time_integrator.cc), so that a run resumed
  /// from a checkpoint rebuilds its factorisations bitwise.
  /// The values matter: on the kramers-moyal M = 2 mesh the ordering from
  /// the pattern alone (UMFPACK without values) cost 2.3x the
  /// factorisation flops (docs/benchmarks.md).
  class LUOrdering
  {
  public:
    /// Analyses \p matrix. Throws std::runtime_error if UMFPACK fails.
    explicit LUOrdering(const dealii::SparseMatrix<double> &matrix);
    LUOrdering(const LUOrdering &) = delete;
    LUOrdering &
    operator=(const LUOrdering &) = delete;
    ~LUOrdering();

    const dealii::SparsityPattern *pattern = nullptr;
    /// The CSR arrays of A with each row's columns sorted (UMFPACK's CSC of
    /// A^T, solved with UMFPACK_At), and where each entry of the matrix's
    /// own storage goes in them.
    std::vector<long>        row_start, column;
    std::vector<std::size_t> destination;
    std::vector<double>      control;
    void                    *symbolic = nullptr;

    /// \p matrix's values in the order of row_start/column.
    void
    gather(const dealii::SparseMatrix<double> &matrix,
           std::vector<double>                &values) const;
  };

  class SparseLU
  {
  public:
    SparseLU()                 = default;
    SparseLU(const SparseLU &) = delete;
    SparseLU &
    operator=(const SparseLU &) = delete;
    ~SparseLU();

    /// Factorises \p matrix (on \p ordering's pattern) with \p ordering,
    /// which must outlive this object; without one, an ordering of
    /// \p matrix itself. Throws std::runtime_error if UMFPACK fails (a
    /// singular matrix).
    void
    initialize(const dealii::SparseMatrix<double> &matrix,
               const LUOrdering                   *ordering = nullptr);
    /// x = A^{-1} b (no iterative refinement).
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;
    /// Floating-point operations of the last numeric factorisation and of
    /// one solve with its factors, as UMFPACK counts them (deterministic:
    /// the time integrator's refactorisation rule uses them, fe/time_integrator.h).
    double
    factorization_flops() const
    {
      return n_factorization_flops;
    }
    double
    solve_flops() const
    {
      return n_solve_flops;
    }

  private:
    void
    free_numeric();

    std::unique_ptr<LUOrdering> own_ordering;
    const LUOrdering           *ordering = nullptr;
    std::vector<double>         values;
    void                       *numeric = nullptr;
    mutable std::vector<long>   work_index;
    mutable std::vector<double> work;
    double                      n_factorization_flops = 0, n_solve_flops = 0;
  };

  /// Solves with S + U V^T for preconditioning: SparseLU of S and the
  /// Sherman-Morrison-Woodbury formula for the low-rank part, as
  /// DirectSolver (fe/discrete_operator.h) does with deal.II's UMFPACK
  /// wrapper for the exact solves.
  class PreconditionerLU
  {
  public:
    void
    initialize(const dealii::SparseMatrix<double> &sparse,
               const LowRank                      &low_rank = {},
               const LUOrdering                   *ordering = nullptr);
    /// x = (S + U V^T)^{-1} b.
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;
    double
    factorization_flops() const
    {
      return lu.factorization_flops();
    }
    /// One application: the sparse solve and the Woodbury correction.
    double
    solve_flops() const;

  private:
    SparseLU                            lu;
    LowRank                             remainder;
    std::vector<dealii::Vector<double>> Z; ///< S^{-1} U
    dealii::FullMatrix<double>          capacitance_inverse;
  };
} // namespace granbath
