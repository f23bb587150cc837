#include "sparse_lu.h"

#include <deal.II/lac/sparsity_pattern.h>

#include <umfpack.h>

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

namespace granbath
{
  LUOrdering::LUOrdering(const dealii::SparseMatrix<double> &matrix)
  {
    const auto &sp = matrix.get_sparsity_pattern();
    const long  n  = matrix.m();
    pattern        = &sp;
    row_start.assign(n + 1, 0);
    destination.assign(sp.n_nonzero_elements(), 0);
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
    control.resize(UMFPACK_CONTROL);
    umfpack_dl_defaults(control.data());
    control[UMFPACK_IRSTEP] = 0; // GMRES corrects the solve
    std::vector<double> values;
    gather(matrix, values);
    const long status = umfpack_dl_symbolic(n,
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

  LUOrdering::~LUOrdering()
  {
    if (symbolic != nullptr)
      umfpack_dl_free_symbolic(&symbolic);
  }

  void
  LUOrdering::gather(const dealii::SparseMatrix<double> &matrix,
                     std::vector<double>                &values) const
  {
    values.resize(column.size());
    for (auto it = matrix.begin(); it != matrix.end(); ++it)
      values[destination[it->global_index()]] = it->value();
  }

  SparseLU::~SparseLU()
  {
    free_numeric();
  }

  void
  SparseLU::free_numeric()
  {
    if (numeric != nullptr)
      umfpack_dl_free_numeric(&numeric);
    numeric = nullptr;
  }

  void
  SparseLU::initialize(const dealii::SparseMatrix<double> &matrix,
                       const LUOrdering                   *given)
  {
    if (given == nullptr && (own_ordering == nullptr ||
                             own_ordering->pattern != &matrix.get_sparsity_pattern()))
      own_ordering = std::make_unique<LUOrdering>(matrix);
    ordering = given != nullptr ? given : own_ordering.get();
    if (ordering->pattern != &matrix.get_sparsity_pattern())
      throw std::logic_error("SparseLU: the ordering is of another sparsity pattern");
    const std::size_t n = matrix.m();
    work_index.resize(n);
    work.resize(5 * n);
    ordering->gather(matrix, values);
    free_numeric();
    std::vector<double> info(UMFPACK_INFO, 0.0);
    const long          status = umfpack_dl_numeric(ordering->row_start.data(),
                                           ordering->column.data(),
                                           values.data(),
                                           ordering->symbolic,
                                           &numeric,
                                           ordering->control.data(),
                                           info.data());
    if (status != UMFPACK_OK)
      throw std::runtime_error("UMFPACK factorisation failed (status " +
                               std::to_string(status) + ")");
    n_factorization_flops = info[UMFPACK_FLOPS];
    // A solve passes once over L and once over U: a multiply and an add each.
    n_solve_flops = 2.0 * (info[UMFPACK_LNZ] + info[UMFPACK_UNZ]);
  }

  void
  SparseLU::vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const
  {
    x.reinit(b.size(), true);
    const long status = umfpack_dl_wsolve(UMFPACK_At,
                                          ordering->row_start.data(),
                                          ordering->column.data(),
                                          values.data(),
                                          x.begin(),
                                          b.begin(),
                                          numeric,
                                          ordering->control.data(),
                                          nullptr,
                                          work_index.data(),
                                          work.data());
    if (status != UMFPACK_OK)
      throw std::runtime_error("UMFPACK solve failed (status " +
                               std::to_string(status) + ")");
  }

  void
  PreconditionerLU::initialize(const dealii::SparseMatrix<double> &sparse,
                               const LowRank                      &low_rank,
                               const LUOrdering                   *ordering)
  {
    lu.initialize(sparse, ordering);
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

  double
  PreconditionerLU::solve_flops() const
  {
    const double n = remainder.rank() == 0 ? 0.0 : double(remainder.U[0].size());
    return lu.solve_flops() + 4.0 * remainder.rank() * n;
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
