#include "discrete_operator.h"

#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/solver_gmres.h>
#include <deal.II/lac/sparsity_pattern.h>

#include <stdexcept>
#include <string>

namespace granbath
{
  using dealii::Vector;

  void
  LowRank::vmult_add(Vector<double>       &dst,
                     const Vector<double> &src,
                     const double          factor) const
  {
    for (unsigned int k = 0; k < U.size(); ++k)
      dst.add(factor * (V[k] * src), U[k]);
  }

  LowRank
  LowRank::scaled(const double factor) const
  {
    LowRank r = *this;
    for (auto &u : r.U)
      u *= factor;
    return r;
  }

  LowRank
  LowRank::without_row(const unsigned int row) const
  {
    LowRank r = *this;
    for (auto &u : r.U)
      u(row) = 0.0;
    return r;
  }

  LowRank
  LowRank::padded(const unsigned int n_extra) const
  {
    LowRank r;
    for (unsigned int k = 0; k < U.size(); ++k)
    {
      Vector<double> u(U[k].size() + n_extra), v(V[k].size() + n_extra);
      for (unsigned int i = 0; i < U[k].size(); ++i)
      {
        u(i) = U[k](i);
        v(i) = V[k](i);
      }
      r.U.push_back(u);
      r.V.push_back(v);
    }
    return r;
  }

  void
  DiscreteOperator::reinit(const dealii::SparsityPattern &sparsity)
  {
    sparse_part.reinit(sparsity);
    low_rank_part = LowRank();
  }

  void
  DiscreteOperator::vmult(Vector<double> &dst, const Vector<double> &src) const
  {
    sparse_part.vmult(dst, src);
    low_rank_part.vmult_add(dst, src);
  }

  void
  DiscreteOperator::Tvmult(Vector<double> &dst, const Vector<double> &src) const
  {
    sparse_part.Tvmult(dst, src);
    for (unsigned int k = 0; k < low_rank_part.rank(); ++k)
      dst.add(low_rank_part.U[k] * src, low_rank_part.V[k]);
  }

  dealii::LinearOperator<Vector<double>>
  DiscreteOperator::linear_operator() const
  {
    dealii::LinearOperator<Vector<double>> op = dealii::linear_operator(sparse_part);
    op.vmult = [this](Vector<double> &dst, const Vector<double> &src)
    { vmult(dst, src); };
    op.vmult_add = [this](Vector<double> &dst, const Vector<double> &src)
    {
      Vector<double> tmp(dst.size());
      vmult(tmp, src);
      dst += tmp;
    };
    op.Tvmult = [this](Vector<double> &dst, const Vector<double> &src)
    { Tvmult(dst, src); };
    op.Tvmult_add = [this](Vector<double> &dst, const Vector<double> &src)
    {
      Vector<double> tmp(dst.size());
      Tvmult(tmp, src);
      dst += tmp;
    };
    return op;
  }

  void
  DirectSolver::initialize(const dealii::SparseMatrix<double> &sparse,
                           const LowRank                      &low_rank,
                           const SparseLU::Refinement          refinement,
                           const bool                          reuse_analysis)
  {
    factorization.initialize(sparse, refinement, reuse_analysis);
    remainder = low_rank;
    Z.clear();
    if (remainder.empty())
      return;
    const unsigned int r = remainder.rank();
    for (const auto &u : remainder.U)
    {
      Z.emplace_back(u.size());
      factorization.vmult(Z.back(), u);
    }
    dealii::FullMatrix<double> capacitance(r, r);
    for (unsigned int i = 0; i < r; ++i)
      for (unsigned int j = 0; j < r; ++j)
        capacitance(i, j) = (i == j ? 1.0 : 0.0) + remainder.V[i] * Z[j];
    capacitance_inverse.reinit(r, r);
    capacitance_inverse.invert(capacitance);
  }

  void
  DirectSolver::correct(Vector<double> &y) const
  {
    if (remainder.empty())
      return;
    const unsigned int  r = remainder.rank();
    std::vector<double> vy(r), t(r, 0.0);
    for (unsigned int k = 0; k < r; ++k)
      vy[k] = remainder.V[k] * y;
    for (unsigned int i = 0; i < r; ++i)
      for (unsigned int j = 0; j < r; ++j)
        t[i] += capacitance_inverse(i, j) * vy[j];
    for (unsigned int k = 0; k < r; ++k)
      y.add(-t[k], Z[k]);
  }

  void
  DirectSolver::vmult(Vector<double> &x, const Vector<double> &b) const
  {
    factorization.vmult(x, b);
    correct(x);
  }

  void
  DirectSolver::solve(Vector<double> &b) const
  {
    factorization.solve(b);
    correct(b);
  }

  void
  restrict_to_pattern(const dealii::SparseMatrix<double> &sparse,
                      const dealii::SparsityPattern      &near,
                      dealii::SparseMatrix<double>       &restricted)
  {
    restricted.reinit(near);
    for (unsigned int i = 0; i < near.n_rows(); ++i)
      for (auto it = near.begin(i); it != near.end(i); ++it)
        restricted.set(i, it->column(), sparse.el(i, it->column()));
  }

  void
  NearFieldSolver::initialize(const dealii::SparseMatrix<double> &sparse,
                              const LowRank                      &low_rank,
                              const dealii::SparsityPattern      &near,
                              const double                        relative_tolerance)
  {
    matrix    = &sparse;
    remainder = low_rank;
    tolerance = relative_tolerance;
    restrict_to_pattern(sparse, near, near_matrix);
    near_solver.initialize(near_matrix, low_rank);
  }

  void
  NearFieldSolver::vmult(Vector<double> &x, const Vector<double> &b) const
  {
    struct Full
    {
      const NearFieldSolver &s;
      void
      vmult(Vector<double> &dst, const Vector<double> &src) const
      {
        s.matrix->vmult(dst, src);
        s.remainder.vmult_add(dst, src);
      }
    };
    near_solver.vmult(x, b); // the initial guess: the near field's answer
    const double norm_b = b.l2_norm();
    iterations          = 0;
    if (norm_b == 0)
      return;
    dealii::SolverControl control(500, tolerance * norm_b, false, false);
    // Right preconditioning: the tolerance is on the true residual.
    dealii::SolverGMRES<Vector<double>>::AdditionalData data(100, true);
    dealii::SolverGMRES<Vector<double>>                 gmres(control, data);
    try
    {
      gmres.solve(Full{*this}, x, b, near_solver);
    }
    catch (const dealii::SolverControl::NoConvergence &e)
    {
      throw std::runtime_error(
          "the near-field preconditioned GMRES did not converge: residual " +
          std::to_string(e.last_residual / norm_b) + " of the right-hand side after " +
          std::to_string(e.last_step) + " iterations");
    }
    iterations = control.last_step();
  }

  bool
  solves_densely(const double n, const double entries)
  {
    // Half of n^2: the dense LU (8 n^2 bytes) then costs at most half the
    // pattern's own 34 bytes per entry (solver/resources.h). 20000 dofs: a
    // 3.2 GB factor and about 5e12 flops.
    return entries >= 0.5 * n * n && n <= 20000;
  }

  void
  DenseSolver::initialize(const dealii::SparseMatrix<double> &sparse,
                          const LowRank                      &low_rank)
  {
    matrix    = &sparse;
    remainder = low_rank;
    // copy_from sizes the matrix (its operator= from a sparse matrix
    // assumes the sizes agree already).
    lu.copy_from(sparse);
    const unsigned int n = sparse.m();
    for (unsigned int k = 0; k < low_rank.rank(); ++k)
      for (unsigned int i = 0; i < n; ++i)
        if (const double u = low_rank.U[k](i); u != 0)
          for (unsigned int j = 0; j < n; ++j)
            lu(i, j) += u * low_rank.V[k](j);
    lu.compute_lu_factorization();
  }

  void
  DenseSolver::vmult(Vector<double> &x, const Vector<double> &b) const
  {
    x = b;
    lu.solve(x);
    Vector<double> residual(b.size());
    matrix->vmult(residual, x);
    remainder.vmult_add(residual, x);
    residual.sadd(-1.0, 1.0, b);
    lu.solve(residual);
    x += residual;
  }

  void
  OperatorSolver::initialize(const dealii::SparseMatrix<double> &sparse,
                             const LowRank                      &low_rank,
                             const dealii::SparsityPattern      *near)
  {
    kind = near == nullptr                                           ? Kind::direct
           : solves_densely(sparse.m(), sparse.n_nonzero_elements()) ? Kind::dense
                                                                     : Kind::near_field;
    if (kind == Kind::near_field)
      near_field.initialize(sparse, low_rank, *near);
    else if (kind == Kind::dense)
      dense.initialize(sparse, low_rank);
    else
      direct.initialize(sparse, low_rank);
  }

  void
  OperatorSolver::vmult(Vector<double> &x, const Vector<double> &b) const
  {
    if (kind == Kind::near_field)
      near_field.vmult(x, b);
    else if (kind == Kind::dense)
      dense.vmult(x, b);
    else
      direct.vmult(x, b);
  }

  void
  OperatorSolver::solve(Vector<double> &b) const
  {
    if (kind == Kind::direct)
      direct.solve(b);
    else
    {
      const Vector<double> rhs = b;
      vmult(b, rhs);
    }
  }
} // namespace granbath
