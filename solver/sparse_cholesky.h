#pragma once
// CHOLMOD's supernodal Cholesky factorisation of a symmetric positive
// definite deal.II SparseMatrix: the mass matrix of the time integrator,
// solved several times per step. Its factor has about half the entries of
// UMFPACK's L + U and its solves work on dense supernodes, so a solve takes
// about a third of the LU's (docs/benchmarks.md, "Stage solves"). A matrix
// that is not symmetric to round-off, or that CHOLMOD finds not positive
// definite, falls back to the sparse LU (SparseLU, no refinement): the
// caller need not know which.
#include <solver/sparse_lu.h>

#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <memory>

namespace granbath
{
  class SparseCholesky
  {
  public:
    SparseCholesky();
    SparseCholesky(const SparseCholesky &) = delete;
    SparseCholesky &
    operator=(const SparseCholesky &) = delete;
    ~SparseCholesky();

    /// Factorise \p matrix (Cholesky if symmetric positive definite,
    /// otherwise LU).
    void
    initialize(const dealii::SparseMatrix<double> &matrix);

    /// x = A^{-1} b.
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;

    /// The factorisation is CHOLMOD's (false: the LU fallback's).
    bool
    is_cholesky() const
    {
      return factor != nullptr;
    }

  private:
    void
    clear();

    struct Cholmod;
    std::unique_ptr<Cholmod> cholmod;
    void                    *factor = nullptr; ///< cholmod_factor
    SparseLU                 fallback;
  };
} // namespace granbath
