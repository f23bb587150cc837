#include "sparse_cholesky.h"

#include <suitesparse/cholmod.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace granbath
{
  /// CHOLMOD's workspace (its "common" object) and the solve's buffers,
  /// reused across solves.
  struct SparseCholesky::Cholmod
  {
    cholmod_common common;
    cholmod_dense *x = nullptr, *y = nullptr, *e = nullptr;
    Cholmod()
    {
      cholmod_l_start(&common);
      // Our own one-line errors: CHOLMOD prints nothing.
      common.print         = 0;
      common.error_handler = nullptr;
    }
    ~Cholmod()
    {
      cholmod_l_free_dense(&x, &common);
      cholmod_l_free_dense(&y, &common);
      cholmod_l_free_dense(&e, &common);
      cholmod_l_finish(&common);
    }
  };

  SparseCholesky::SparseCholesky() : cholmod(std::make_unique<Cholmod>())
  {
  }

  SparseCholesky::~SparseCholesky()
  {
    clear();
  }

  void
  SparseCholesky::clear()
  {
    if (factor != nullptr)
    {
      auto *L = static_cast<cholmod_factor *>(factor);
      cholmod_l_free_factor(&L, &cholmod->common);
    }
    factor = nullptr;
  }

  void
  SparseCholesky::initialize(const dealii::SparseMatrix<double> &matrix)
  {
    if (matrix.m() != matrix.n())
      throw std::logic_error("SparseCholesky: the matrix is not square");
    clear();
    const long n = matrix.m();
    // Symmetric to round-off? Then its upper triangle, column by column:
    // row r of the CSR holds column r of A^T = A.
    double largest = 0, asymmetry = 0;
    for (long row = 0; row < n; ++row)
      for (auto it = matrix.begin(row); it != matrix.end(row); ++it)
      {
        largest = std::max(largest, std::abs(it->value()));
        if (static_cast<long>(it->column()) > row)
          asymmetry =
              std::max(asymmetry, std::abs(it->value() - matrix.el(it->column(), row)));
      }
    if (!(asymmetry <= 1e-14 * largest))
    {
      fallback.initialize(matrix, SparseLU::Refinement::none);
      return;
    }
    std::vector<long>                    Ap(n + 1, 0), Ai;
    std::vector<double>                  Ax;
    std::vector<std::pair<long, double>> entries;
    Ai.reserve(matrix.n_nonzero_elements() / 2 + n);
    Ax.reserve(matrix.n_nonzero_elements() / 2 + n);
    for (long row = 0; row < n; ++row)
    {
      entries.clear();
      for (auto it = matrix.begin(row); it != matrix.end(row); ++it)
        if (static_cast<long>(it->column()) <= row)
          entries.emplace_back(it->column(), it->value());
      std::sort(entries.begin(),
                entries.end(),
                [](const auto &a, const auto &b) { return a.first < b.first; });
      for (const auto &[column, value] : entries)
      {
        Ai.push_back(column);
        Ax.push_back(value);
      }
      Ap[row + 1] = static_cast<long>(Ai.size());
    }
    cholmod_sparse A;
    std::memset(&A, 0, sizeof A);
    A.nrow            = n;
    A.ncol            = n;
    A.nzmax           = Ax.size();
    A.p               = Ap.data();
    A.i               = Ai.data();
    A.x               = Ax.data();
    A.stype           = 1; // the upper triangle is stored
    A.itype           = CHOLMOD_LONG;
    A.xtype           = CHOLMOD_REAL;
    A.dtype           = CHOLMOD_DOUBLE;
    A.sorted          = 1;
    A.packed          = 1;
    cholmod_common &c = cholmod->common;
    cholmod_factor *L = cholmod_l_analyze(&A, &c);
    if (L != nullptr && c.status == CHOLMOD_OK)
      cholmod_l_factorize(&A, L, &c);
    if (L == nullptr || c.status != CHOLMOD_OK || L->minor < L->n)
    {
      // Not positive definite (or out of memory: the LU then reports it).
      if (L != nullptr)
        cholmod_l_free_factor(&L, &c);
      fallback.initialize(matrix, SparseLU::Refinement::none);
      return;
    }
    factor = L;
  }

  void
  SparseCholesky::vmult(dealii::Vector<double>       &x,
                        const dealii::Vector<double> &b) const
  {
    if (factor == nullptr)
    {
      fallback.vmult(x, b);
      return;
    }
    cholmod_dense B;
    std::memset(&B, 0, sizeof B);
    B.nrow     = b.size();
    B.ncol     = 1;
    B.nzmax    = b.size();
    B.d        = b.size();
    B.x        = const_cast<double *>(b.begin());
    B.xtype    = CHOLMOD_REAL;
    B.dtype    = CHOLMOD_DOUBLE;
    Cholmod &c = *cholmod;
    if (!cholmod_l_solve2(CHOLMOD_A,
                          static_cast<cholmod_factor *>(factor),
                          &B,
                          nullptr,
                          &c.x,
                          nullptr,
                          &c.y,
                          &c.e,
                          &c.common))
      throw std::runtime_error(
          "the sparse Cholesky solve (CHOLMOD) failed with status " +
          std::to_string(c.common.status));
    x.reinit(b.size(), true);
    std::memcpy(x.begin(), c.x->x, b.size() * sizeof(double));
  }
} // namespace granbath
