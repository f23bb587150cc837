#include "sparse_lu.h"

#include <deal.II/lac/sparsity_pattern.h>

#include <umfpack.h>

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

namespace granbath
{
  SparseLU::~SparseLU()
  {
    free_numeric();
    if (symbolic != nullptr)
      umfpack_dl_free_symbolic(&symbolic);
  }

  void
  SparseLU::free_numeric()
  {
    if (numeric != nullptr)
      umfpack_dl_free_numeric(&numeric);
    numeric = nullptr;
  }

  void
  SparseLU::initialize(const dealii::SparseMatrix<double> &matrix)
  {
    const auto &sp = matrix.get_sparsity_pattern();
    const long  n  = matrix.m();
    if (pattern != &sp || n_entries != sp.n_nonzero_elements())
    {
      free_numeric();
      if (symbolic != nullptr)
        umfpack_dl_free_symbolic(&symbolic);
      symbolic  = nullptr;
      pattern   = &sp;
      n_entries = sp.n_nonzero_elements();
      row_start.assign(n + 1, 0);
      column.clear();
      destination.assign(n_entries, 0);
      // deal.II stores the diagonal first in each row: sort by column, and
      // remember each entry's position in the matrix's own storage.
      std::vector<std::pair<long, std::size_t>> row;
      for (long i = 0; i < n; ++i)
      {
        row.clear();
        for (auto it = sp.begin(i); it != sp.end(i); ++it)
          row.emplace_back(it->column(), it->global_index());
        std::sort(row.begin(), row.end());
        for (const auto &[j, k] : row)
        {
          destination[k] = column.size();
          column.push_back(j);
        }
        row_start[i + 1] = column.size();
      }
      values.resize(column.size());
      control.resize(UMFPACK_CONTROL);
      umfpack_dl_defaults(control.data());
      control[UMFPACK_IRSTEP] = 0; // GMRES corrects the solve
      work_index.resize(n);
      work.resize(5 * n);
    }
    for (auto it = matrix.begin(); it != matrix.end(); ++it)
      values[destination[it->global_index()]] = it->value();
    long status = 0;
    if (symbolic == nullptr)
    {
      status = umfpack_dl_symbolic(n,
                                   n,
                                   row_start.data(),
                                   column.data(),
                                   values.data(),
                                   &symbolic,
                                   control.data(),
                                   nullptr);
      if (status != UMFPACK_OK)
        throw std::runtime_error("UMFPACK symbolic analysis failed (status " +
                                 std::to_string(status) + ")");
    }
    free_numeric();
    status = umfpack_dl_numeric(row_start.data(),
                                column.data(),
                                values.data(),
                                symbolic,
                                &numeric,
                                control.data(),
                                nullptr);
    if (status != UMFPACK_OK)
      throw std::runtime_error("UMFPACK factorisation failed (status " +
                               std::to_string(status) + ")");
  }

  void
  SparseLU::vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const
  {
    x.reinit(b.size(), true);
    const long status = umfpack_dl_wsolve(UMFPACK_At,
                                          row_start.data(),
                                          column.data(),
                                          values.data(),
                                          x.begin(),
                                          b.begin(),
                                          numeric,
                                          control.data(),
                                          nullptr,
                                          work_index.data(),
                                          work.data());
    if (status != UMFPACK_OK)
      throw std::runtime_error("UMFPACK solve failed (status " +
                               std::to_string(status) + ")");
  }

  void
  PreconditionerLU::initialize(const dealii::SparseMatrix<double> &sparse,
                               const LowRank                      &low_rank)
  {
    lu.initialize(sparse);
    remainder = low_rank;
    Z.clear();
    const unsigned int r = remainder.rank();
    if (r == 0)
      return;
    for (const auto &u : remainder.U)
    {
      Z.emplace_back(u.size());
      lu.vmult(Z.back(), u);
    }
    dealii::FullMatrix<double> capacitance(r, r);
    for (unsigned int i = 0; i < r; ++i)
      for (unsigned int j = 0; j < r; ++j)
        capacitance(i, j) = (i == j ? 1.0 : 0.0) + remainder.V[i] * Z[j];
    capacitance_inverse.reinit(r, r);
    capacitance_inverse.invert(capacitance);
  }

  void
  PreconditionerLU::vmult(dealii::Vector<double>       &x,
                          const dealii::Vector<double> &b) const
  {
    lu.vmult(x, b);
    const unsigned int r = remainder.rank();
    if (r == 0)
      return;
    std::vector<double> vx(r), t(r, 0.0);
    for (unsigned int k = 0; k < r; ++k)
      vx[k] = remainder.V[k] * x;
    for (unsigned int i = 0; i < r; ++i)
      for (unsigned int j = 0; j < r; ++j)
        t[i] += capacitance_inverse(i, j) * vx[j];
    for (unsigned int k = 0; k < r; ++k)
      x.add(-t[k], Z[k]);
  }
} // namespace granbath
