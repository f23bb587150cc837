#include "sparse_lu.h"

#include <suitesparse/umfpack.h>

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

namespace granbath
{
  SparseLU::~SparseLU()
  {
    clear_numeric();
    clear_symbolic();
  }

  void
  SparseLU::clear_numeric()
  {
    if (numeric != nullptr)
      umfpack_dl_free_numeric(&numeric);
    numeric = nullptr;
  }

  void
  SparseLU::clear_symbolic()
  {
    if (symbolic != nullptr)
      umfpack_dl_free_symbolic(&symbolic);
    symbolic = nullptr;
    pattern  = nullptr;
  }

  void
  SparseLU::initialize(const dealii::SparseMatrix<double> &matrix,
                       const Refinement                    refinement,
                       const bool                          reuse_analysis)
  {
    if (matrix.m() != matrix.n())
      throw std::logic_error("SparseLU: the matrix is not square");
    if (control.empty())
    {
      control.resize(UMFPACK_CONTROL);
      umfpack_dl_defaults(control.data());
    }
    control[UMFPACK_IRSTEP] = refinement == Refinement::none ? 0 : 2;

    const dealii::SparsityPattern &sp  = matrix.get_sparsity_pattern();
    const long                     n   = matrix.m();
    const std::size_t              nnz = matrix.n_nonzero_elements();
    const bool same_pattern = reuse_analysis && symbolic != nullptr && pattern == &sp &&
                              pattern_entries == nnz &&
                              Ap.size() == static_cast<std::size_t>(n + 1);
    clear_numeric();
    if (!same_pattern)
      clear_symbolic();

    // The CSR rows of the matrix are the columns of its transpose, which is
    // what UMFPACK factorises (solves then use UMFPACK_At); UMFPACK wants
    // the indices of each column sorted, and deal.II stores the diagonal
    // first in each row.
    Ap.resize(n + 1);
    Ai.resize(nnz);
    Ax.resize(nnz);
    Ap[0] = 0;
    for (long row = 0; row < n; ++row)
      Ap[row + 1] = Ap[row] + matrix.get_row_length(row);
    std::vector<std::pair<long, double>> entries;
    for (long row = 0; row < n; ++row)
    {
      entries.clear();
      for (auto it = matrix.begin(row); it != matrix.end(row); ++it)
        entries.emplace_back(it->column(), it->value());
      std::sort(entries.begin(),
                entries.end(),
                [](const auto &a, const auto &b) { return a.first < b.first; });
      for (std::size_t k = 0; k < entries.size(); ++k)
      {
        Ai[Ap[row] + k] = entries[k].first;
        Ax[Ap[row] + k] = entries[k].second;
      }
    }

    int status = UMFPACK_OK;
    if (symbolic == nullptr)
    {
      status = umfpack_dl_symbolic(
          n, n, Ap.data(), Ai.data(), Ax.data(), &symbolic, control.data(), nullptr);
      if (status != UMFPACK_OK)
      {
        clear_symbolic();
        throw std::runtime_error(
            "the sparse LU's analysis (UMFPACK) failed with status " +
            std::to_string(status));
      }
      pattern         = &sp;
      pattern_entries = nnz;
    }
    std::vector<double> info(UMFPACK_INFO, 0.0);
    status = umfpack_dl_numeric(Ap.data(),
                                Ai.data(),
                                Ax.data(),
                                symbolic,
                                &numeric,
                                control.data(),
                                info.data());
    if (status != UMFPACK_OK)
    {
      clear_numeric();
      throw std::runtime_error(
          "the sparse LU (UMFPACK) failed with status " + std::to_string(status) +
          (status == UMFPACK_WARNING_singular_matrix ? " (singular matrix)" : ""));
    }
    lu_entries = info[UMFPACK_LNZ] + info[UMFPACK_UNZ];
    if (!reuse_analysis)
      clear_symbolic();
  }

  void
  SparseLU::solve(dealii::Vector<double> &b) const
  {
    if (numeric == nullptr)
      throw std::logic_error("SparseLU::solve before initialize");
    const dealii::Vector<double> rhs    = b;
    const int                    status = umfpack_dl_solve(UMFPACK_At,
                                        Ap.data(),
                                        Ai.data(),
                                        Ax.data(),
                                        b.begin(),
                                        rhs.begin(),
                                        numeric,
                                        control.data(),
                                        nullptr);
    if (status != UMFPACK_OK)
      throw std::runtime_error("the sparse LU solve (UMFPACK) failed with status " +
                               std::to_string(status));
  }

  void
  SparseLU::vmult(dealii::Vector<double> &x, const dealii::Vector<double> &b) const
  {
    x = b;
    solve(x);
  }
} // namespace granbath
