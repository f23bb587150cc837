#pragma once
// UMFPACK's sparse LU of a deal.II SparseMatrix, with the two controls that
// deal.II 9.4's SparseDirectUMFPACK does not expose and the time integrator
// needs (docs/benchmarks.md, "Stage solves"):
//  - the number of iterative-refinement steps. UMFPACK's default (up to 2)
//    is what SparseDirectUMFPACK uses; each step computes a residual and a
//    backward error over the whole matrix and solves again, and one step is
//    nearly always taken: a solve costs 4.4x the two triangular sweeps
//    (60 ms against 13.7 ms for 68121 dofs, Q4). Where the factorisation
//    preconditions a Krylov solve that checks the true residual, or the
//    matrix is well conditioned (the mass matrix), refinement is wasted.
//  - reuse of the symbolic analysis (the column ordering and the frontal
//    structure) for matrices on one sparsity pattern: the stage matrices
//    M - gamma K of one run differ only in gamma. The analysis is about a
//    quarter of the factorisation's time.
// With Refinement::umfpack_default and no reuse the arithmetic is that of
// SparseDirectUMFPACK (the same arrays: the CSR rows handed over as columns
// of the transpose, sorted; the same defaults; solved with UMFPACK_At), so
// results are bitwise those of deal.II's wrapper.

#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <vector>

namespace granbath
{
  class SparseLU
  {
  public:
    enum class Refinement
    {
      umfpack_default, ///< up to 2 steps (UMFPACK's and deal.II's default)
      none             ///< the two triangular sweeps only
    };

    SparseLU()                 = default;
    SparseLU(const SparseLU &) = delete;
    SparseLU &
    operator=(const SparseLU &) = delete;
    ~SparseLU();

    /// Factorise \p matrix. With \p reuse_analysis, the symbolic analysis of
    /// the previous matrix is kept if \p matrix is on the same sparsity
    /// pattern (the same object, unchanged in size and entries).
    void
    initialize(const dealii::SparseMatrix<double> &matrix,
               Refinement refinement     = Refinement::umfpack_default,
               bool       reuse_analysis = false);

    /// x = A^{-1} b.
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;
    /// b = A^{-1} b in place.
    void
    solve(dealii::Vector<double> &b) const;

    bool
    empty() const
    {
      return numeric == nullptr;
    }
    /// Entries of L and U (the memory of the factors: 12 bytes each).
    double
    factor_entries() const
    {
      return lu_entries;
    }

  private:
    void
    clear_numeric();
    void
    clear_symbolic();

    std::vector<long>              Ap, Ai;
    std::vector<double>            Ax;
    const dealii::SparsityPattern *pattern         = nullptr;
    std::size_t                    pattern_entries = 0;
    void                          *symbolic        = nullptr;
    void                          *numeric         = nullptr;
    std::vector<double>            control;
    double                         lu_entries = 0;
  };
} // namespace granbath
