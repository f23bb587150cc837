#include "spectrum.h"

#include <deal.II/lac/arpack_solver.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/vector.h>

#include <algorithm>

namespace granbath
{
  std::vector<std::complex<double>>
  slowest_modes(const dealii::SparseMatrix<double> &mass,
                const DiscreteOperator             &op,
                const unsigned int                  n_modes,
                const double                        shift)
  {
    using namespace dealii;
    SparseMatrix<double> shifted(mass.get_sparsity_pattern());
    shifted.copy_from(op.sparse());
    shifted.add(-shift, mass);
    OperatorSolver inverse;
    inverse.initialize(shifted, op.low_rank(), op.near_field());

    const unsigned int n_arnoldi = std::max(2 * n_modes + 2, 20u);
    SolverControl control(std::max<unsigned int>(op.m(), 1000), 1e-12, false, false);
    ArpackSolver::AdditionalData data(
        n_arnoldi, ArpackSolver::largest_magnitude, false);
    ArpackSolver eigensolver(control, data);
    eigensolver.set_shift(shift);

    std::vector<std::complex<double>> eigenvalues(n_modes);
    std::vector<Vector<double>>       eigenvectors(n_modes + 1, Vector<double>(op.m()));
    eigensolver.solve(op, mass, inverse, eigenvalues, eigenvectors, n_modes);
    std::sort(eigenvalues.begin(),
              eigenvalues.end(),
              [](const auto &a, const auto &b) { return a.real() > b.real(); });
    return eigenvalues;
  }
} // namespace granbath
