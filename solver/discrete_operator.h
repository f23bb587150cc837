#pragma once
// The discrete operator K of M h' = K h, in the form every solver accepts
// whether or not an effect is nonlocal (docs/architecture.md):
//   K = S + U V^T,
// S sparse (fluxes and loss rates on the neighbour pattern of the mesh), and a
// low-rank part U V^T from the separable gain integrals (column k of U: the
// target of gain term k tested with phi_i; column k of V: its source rate
// against the trial functions). Products use all parts. Factorisations are
// built from what is sparse: DirectSolver factorises S with UMFPACK and adds
// the low-rank part exactly by the Sherman-Morrison-Woodbury formula, so a
// solve with K costs one sparse solve plus rank-many dot products, and a
// purely local operator is solved exactly as before (bitwise).

#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/lapack_full_matrix.h>
#include <deal.II/lac/linear_operator.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <solver/sparse_lu.h>

#include <vector>

namespace granbath
{
  /// U V^T with columns U[k], V[k].
  struct LowRank
  {
    std::vector<dealii::Vector<double>> U, V;

    bool
    empty() const
    {
      return U.empty();
    }
    unsigned int
    rank() const
    {
      return U.size();
    }
    /// dst += factor U V^T src.
    void
    vmult_add(dealii::Vector<double>       &dst,
              const dealii::Vector<double> &src,
              double                        factor = 1.0) const;
    /// The same low-rank part scaled by \p factor.
    LowRank
    scaled(double factor) const;
    /// Row \p row of U set to zero (for a system whose row is replaced).
    LowRank
    without_row(unsigned int row) const;
    /// Both factors extended by \p n_extra zero entries (for bordered systems).
    LowRank
    padded(unsigned int n_extra) const;
  };

  class DiscreteOperator
  {
  public:
    /// Sizes the sparse part on \p sparsity and clears the low-rank part.
    void
    reinit(const dealii::SparsityPattern &sparsity);

    const dealii::SparseMatrix<double> &
    sparse() const
    {
      return sparse_part;
    }
    dealii::SparseMatrix<double> &
    sparse()
    {
      return sparse_part;
    }
    const LowRank &
    low_rank() const
    {
      return low_rank_part;
    }
    LowRank &
    low_rank()
    {
      return low_rank_part;
    }
    /// No nonlocal part: K is the sparse matrix.
    bool
    is_sparse() const
    {
      return low_rank_part.empty();
    }
    unsigned int
    m() const
    {
      return sparse_part.m();
    }
    unsigned int
    n() const
    {
      return sparse_part.n();
    }

    /// The mesh's neighbour pattern, when the sparse part couples beyond it
    /// (a jump kernel's reach): solvers then factorise only this near field
    /// and iterate on the whole K (NearFieldSolver); nullptr when S is local.
    void
    set_near_field(const dealii::SparsityPattern *pattern)
    {
      near_pattern = pattern;
    }
    const dealii::SparsityPattern *
    near_field() const
    {
      return near_pattern;
    }
    /// dst = K src.
    void
    vmult(dealii::Vector<double> &dst, const dealii::Vector<double> &src) const;
    /// dst = K^T src.
    void
    Tvmult(dealii::Vector<double> &dst, const dealii::Vector<double> &src) const;

    /// K as a deal.II LinearOperator (for composing with other operators).
    dealii::LinearOperator<dealii::Vector<double>>
    linear_operator() const;

  private:
    dealii::SparseMatrix<double>   sparse_part;
    LowRank                        low_rank_part;
    const dealii::SparsityPattern *near_pattern = nullptr;
  };

  /// Exact solves with S + U V^T: UMFPACK for S, Woodbury for U V^T:
  ///   (S + U V^T)^{-1} b = y - Z (I + V^T Z)^{-1} V^T y,  y = S^{-1} b,
  ///   Z = S^{-1} U (rank-many solves, once).
  class DirectSolver
  {
  public:
    /// \p refinement and \p reuse_analysis: see SparseLU (the defaults are
    /// deal.II's SparseDirectUMFPACK, bitwise).
    void
    initialize(const dealii::SparseMatrix<double> &sparse,
               const LowRank                      &low_rank = {},
               SparseLU::Refinement refinement = SparseLU::Refinement::umfpack_default,
               bool                 reuse_analysis = false);
    /// x = (S + U V^T)^{-1} b.
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;
    /// b = (S + U V^T)^{-1} b in place.
    void
    solve(dealii::Vector<double> &b) const;

  private:
    void
    correct(dealii::Vector<double> &y) const;

    SparseLU                            factorization;
    LowRank                             remainder;
    std::vector<dealii::Vector<double>> Z;
    dealii::FullMatrix<double>          capacitance_inverse;
  };

  /// The entries of \p sparse on the narrower pattern \p near (a subset of
  /// its own): the near field of a jump kernel's operator, on the mesh's
  /// neighbour pattern.
  void
  restrict_to_pattern(const dealii::SparseMatrix<double> &sparse,
                      const dealii::SparsityPattern      &near,
                      dealii::SparseMatrix<double>       &restricted);

  /// Solves with A = S + U V^T when S couples far beyond the mesh's
  /// neighbours (a jump kernel couples every cell within its reach, at small
  /// M every cell of the domain): GMRES on A itself, whose products cost one
  /// pass over S, preconditioned by the exact DirectSolver of S's near field
  /// (its entries on the neighbour pattern) plus U V^T. The factorisation's
  /// cost is then that of a local operator's, whatever the kernel's reach.
  /// Throws std::runtime_error if GMRES does not reach the tolerance.
  class NearFieldSolver
  {
  public:
    void
    initialize(const dealii::SparseMatrix<double> &sparse,
               const LowRank                      &low_rank,
               const dealii::SparsityPattern      &near,
               double                              relative_tolerance = 1e-13);
    /// x = A^{-1} b.
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;
    /// GMRES iterations of the last solve.
    unsigned int
    last_iterations() const
    {
      return iterations;
    }

  private:
    const dealii::SparseMatrix<double> *matrix = nullptr;
    LowRank                             remainder;
    dealii::SparseMatrix<double>        near_matrix;
    DirectSolver                        near_solver;
    double                              tolerance  = 1e-13;
    mutable unsigned int                iterations = 0;
  };

  /// Exact solves with A = S + U V^T as one dense LU (LAPACK's getrf with
  /// partial pivoting, OpenBLAS's threads), for a jump kernel whose pattern
  /// fills most of n^2 (small M, where the kernel reaches across the
  /// domain): there the near field is a weak preconditioner and every GMRES
  /// iteration a pass over nearly n^2 entries, while the dense LU costs
  /// 2n^3/3 flops once and 2n^2 per solve (docs/effect_boltzmann.md, "Three
  /// dimensions"). Each solve takes one step of iterative refinement with
  /// the sparse A, which restores the accuracy that pivoting growth costs.
  class DenseSolver
  {
  public:
    void
    initialize(const dealii::SparseMatrix<double> &sparse, const LowRank &low_rank);
    /// x = A^{-1} b.
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;

  private:
    const dealii::SparseMatrix<double> *matrix = nullptr;
    LowRank                             remainder;
    dealii::LAPACKFullMatrix<double>    lu;
  };

  /// Whether OperatorSolver solves a jump kernel's operator of \p n dofs
  /// and \p entries pattern entries densely (DenseSolver): where the pattern
  /// holds most of n^2 and the dense LU is small enough (criterion and
  /// measurements: docs/effect_boltzmann.md, "Three dimensions").
  bool
  solves_densely(double n, double entries);

  /// The solver every FE solve uses for S + U V^T: the exact DirectSolver
  /// when S is local (\p near = nullptr); when S is a jump kernel's wide
  /// pattern, the DenseSolver where solves_densely says so, else the
  /// NearFieldSolver on \p near.
  class OperatorSolver
  {
  public:
    void
    initialize(const dealii::SparseMatrix<double> &sparse,
               const LowRank                      &low_rank,
               const dealii::SparsityPattern      *near);
    /// x = (S + U V^T)^{-1} b.
    void
    vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const;
    /// b = (S + U V^T)^{-1} b in place.
    void
    solve(dealii::Vector<double> &b) const;

  private:
    enum class Kind
    {
      direct,
      near_field,
      dense
    };
    Kind            kind = Kind::direct;
    DirectSolver    direct;
    NearFieldSolver near_field;
    DenseSolver     dense;
  };
} // namespace granbath
