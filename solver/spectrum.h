#pragma once
// Relaxation spectrum of the FE operator: the slowest modes of M h' = K h,
// i.e. the generalised eigenvalues K x = lambda M x closest to 0. lambda = 0 is
// the stationary state; -Re(lambda_1) is the asymptotic relaxation rate of P
// towards it, in units of the reference Gamma/M (scaled time).
//
// Computed by ARPACK in shift-invert mode (deal.II's ArpackSolver) with the
// direct solver of K - sigma M (UMFPACK of the sparse part, Woodbury for a
// gain part; solver/discrete_operator.h), sigma > 0 so that it is nonsingular.
// For the Ornstein-Uhlenbeck operator A = -(v - mu), B = I the exact spectrum is
// lambda = -(n_x + n_y), n_x, n_y = 0, 1, 2, ... (Hermite functions).

#include <solver/discrete_operator.h>

#include <deal.II/lac/sparse_matrix.h>

#include <complex>
#include <vector>

namespace granbath
{
  /// The \p n_modes eigenvalues of K x = lambda M x closest to \p shift, sorted
  /// by decreasing real part (the stationary eigenvalue 0 first). Throws if a
  /// returned pair's residual || K x - lambda M x || exceeds 1e-10 of
  /// || K x || + max(|lambda|, 1) || M x || (a value of M's numerical null
  /// space, not a mode).
  std::vector<std::complex<double>>
  slowest_modes(const dealii::SparseMatrix<double> &mass,
                const DiscreteOperator             &op,
                unsigned int                        n_modes,
                double                              shift = 0.25);
} // namespace granbath
