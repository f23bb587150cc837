#include "spectrum.h"

#include <deal.II/base/exceptions.h>
#include <deal.II/lac/arpack_solver.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/vector.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace granbath
{
  namespace
  {
    using dealii::SparseMatrix;
    using dealii::Vector;

    /// || K x - lambda M x || / (|| K x || + max(|lambda|, 1) || M x ||) (the
    /// eigenvalues are in units of Gamma/M, of order 1; the 1 keeps lambda = 0
    /// from dividing round-off by round-off),
    /// x = a + i b (b = 0 for a real lambda; either sign of b for a complex
    /// one, as the pair's two members share the two real vectors).
    double
    relative_residual(const SparseMatrix<double> &mass,
                      const DiscreteOperator     &op,
                      const std::complex<double>  lambda,
                      const Vector<double>       &a,
                      const Vector<double>       *b)
    {
      const unsigned int n = a.size();
      Vector<double>     Ka(n), Ma(n), Kb(n), Mb(n);
      op.vmult(Ka, a);
      mass.vmult(Ma, a);
      if (b == nullptr)
      {
        Vector<double> r = Ka;
        r.add(-lambda.real(), Ma);
        return r.l2_norm() /
               (Ka.l2_norm() + std::max(std::abs(lambda), 1.0) * Ma.l2_norm());
      }
      op.vmult(Kb, *b);
      mass.vmult(Mb, *b);
      const double scale =
          std::hypot(Ka.l2_norm(), Kb.l2_norm()) +
          std::max(std::abs(lambda), 1.0) * std::hypot(Ma.l2_norm(), Mb.l2_norm());
      double best = std::numeric_limits<double>::infinity();
      for (const double sign : {1.0, -1.0})
      {
        // K (a + i s b) = (lr + i li)(M a + i s M b).
        const double   lr = lambda.real(), li = lambda.imag() * sign;
        Vector<double> re = Ka, im = Kb;
        re.add(-lr, Ma, li, Mb);
        im.add(-lr, Mb, -li, Ma);
        best = std::min(best, std::hypot(re.l2_norm(), im.l2_norm()) / scale);
      }
      return best;
    }
  } // namespace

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
    // Every pair is checked against K and M themselves, not ARPACK's own
    // estimate for the shifted inverse. With the Gaussian-ratio unknown M's
    // condition number reaches 1e25 (its diagonal at the domain's edge is
    // 3e-19 of the largest), and Arnoldi can return values that belong to
    // that numerical null space, not to the physics: on the default 0.5-cell
    // mesh of boltzmann M = 2, four values at -1.0965 with residuals 4e-9 to
    // 1.5e-8; dense QZ of the same pencil puts eigenvalues -1.0965 ... -1.1033
    // there with condition numbers 1e25, where the modes found on every mesh
    // have 1e14 to 1e16 and residuals 1e-15 to 1e-13 (docs/effect_boltzmann.md,
    // "The temperature mode").
    double worst = 0;
    for (unsigned int i = 0; i < n_modes; ++i)
      if (eigenvalues[i].imag() == 0)
        worst = std::max(
            worst,
            relative_residual(mass, op, eigenvalues[i], eigenvectors[i], nullptr));
      else
      {
        worst = std::max(
            worst,
            relative_residual(
                mass, op, eigenvalues[i], eigenvectors[i], &eigenvectors[i + 1]));
        ++i; // its conjugate: the same two vectors
      }
    AssertThrow(
        worst <= 1e-10,
        ExcMessage(
            "the eigensolver returned a mode that is not one (relative residual " +
            std::to_string(worst) + ")"));
    std::sort(eigenvalues.begin(),
              eigenvalues.end(),
              [](const auto &a, const auto &b) { return a.real() > b.real(); });
    return eigenvalues;
  }
} // namespace granbath
