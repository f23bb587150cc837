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

#include <vector>

namespace granbath
{
  class SparseLU
  {
  public:
    SparseLU()                 = default;
    SparseLU(const SparseLU &) = delete;
    SparseLU &
    operator=(const SparseLU &) = delete;
    ~SparseLU();

    /// Factorises \p matrix; the ordering of the first call is reused while
    /// the sparsity pattern stays the same object. Throws std::runtime_error
    /// if UMFPACK fails (a singular matrix).
    void
    initialize(const dealii::SparseMatrix<double> &matrix);
    /// x = A^{-1} b (no iterative refinement).
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;

  private:
    void
    free_numeric();

    const dealii::SparsityPattern *pattern   = nullptr;
    std::size_t                    n_entries = 0;
    /// The CSR arrays of A with each row's columns sorted (UMFPACK's CSC of
    /// A^T, solved with UMFPACK_At), and where each entry of the matrix's
    /// own storage goes in them.
    std::vector<long>           row_start, column;
    std::vector<std::size_t>    destination;
    std::vector<double>         values;
    std::vector<double>         control;
    void                       *symbolic = nullptr;
    void                       *numeric  = nullptr;
    mutable std::vector<long>   work_index;
    mutable std::vector<double> work;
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
               const LowRank                      &low_rank = {});
    /// x = (S + U V^T)^{-1} b.
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;

  private:
    SparseLU                            lu;
    LowRank                             remainder;
    std::vector<dealii::Vector<double>> Z; ///< S^{-1} U
    dealii::FullMatrix<double>          capacitance_inverse;
  };
} // namespace granbath
