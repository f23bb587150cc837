#pragma once
// Post-processing of an FE stationary state for the comparison with the Monte
// Carlo (Task = compare): the velocity autocorrelation of the FE operator, the
// probability of histogram bins, and point values of P.
//
// Velocity autocorrelation. With the stationary P_s and the FE operator L
// (M y' = K y in the problem's scaled units), the connected autocorrelation of
// component k is
//   C_k(t) = int (v_k - <v_k>) [e^{L t} ((v_k - <v_k>) P_s)](v) dv,
// the FE form of <dV_k(t) dV_k(0)>. Discretely, with x_k the nodal coefficients
// of v_k - <v_k> (exact: Q_p contains linear functions) and
// b_k,i = int phi_i (v_k - <v_k>) P_s (the weighted L2 projection y0 = M^{-1} b_k
// of (v_k - <v_k>) P_s into the trial space w phi_j):
//   C_k(t)  = x_k^T M y(t),  M y' = K y,  y(0) = y0,
//   C_k(0)  = x_k^T b_k     = <(v_k - <v_k>)^2>           (exact moment of P_s),
//   C_k'(0) = x_k^T K y0                                   (exact for the operator),
//   int_0^inf C_k dt = x_k^T M g,  K g = -b_k, c^T g = 0  (c_i = int w phi_i),
// the last from int_0^inf e^{A t} y0 dt = -A^{-1} y0 with A = M^{-1} K on the
// zero-mass subspace (c^T y0 = int (v_k - <v_k>) P_s = 0: the right-hand side has
// zero mass, so the bordered system [K c; c^T 0] is consistent and its
// multiplier vanishes). All three use the same quadrature, so the Langevin
// (Ornstein-Uhlenbeck) operator with the Gaussian-ratio unknown gives C(0) = T/M,
// -C'(0)/C(0) = Gamma/M and D_tr = T/Gamma to round-off (tested). Like the Monte
// Carlo, everything is averaged over x and y: C = (C_x + C_y)/2 and the decay
// rate is -(C_x'(0) + C_y'(0))/(C_x(0) + C_y(0)).
//
// C(t) itself, at the requested lags, by one of two methods:
// - krylov (default): shift-invert Arnoldi with shift 0 (van den Eshof and
//   Hochbruck, SIAM J. Sci. Comput. 27 (2006) 1438). The Krylov space of A^{-1}
//   from y0 in the M inner product, V_m with V_m^T M V_m = I and
//   H_m = V_m^T M A^{-1} V_m, gives e^{tA} y0 ~ |y0|_M V_m exp(t H_m^{-1}) e_1.
//   Each vector costs one solve with the bordered K that the D_tr solve has
//   already factorised. The space is built for the slow end of the spectrum,
//   which is all C(t) sees; C(0) and int C dt are reproduced exactly (y0 and
//   A^{-1} y0 lie in the space). The change of C(t) when the last quarter of the
//   basis is dropped is reported as the Krylov error.
// - time_integration: ARKODE (solver/time_integrator.h), M y' = K y from y0.
//   Exact up to its tolerances, but the Kramers-Moyal operator on its power-law
//   domain (|v| up to 1e3 thermal speeds at M = 2) is so stiff in the far field
//   that this takes many minutes there; kept as the independent check of the
//   Krylov method (tests/unit/app_monte_carlo_vs_fe_test.cc).

#include <solver/fokker_planck.h>

#include <deal.II/lac/vector.h>

#include <vector>

namespace granbath
{
  enum class CorrelationMethod
  {
    krylov,          ///< shift-invert Arnoldi (default; see above)
    time_integration ///< ARKODE with the scene's Time stepping settings
  };

  /// Physical units throughout.
  struct FeCorrelation
  {
    double              C0;                 ///< C(0) = <|dV|^2>/d
    double              initial_decay_rate; ///< -C'(0)/C(0)
    double              D_tr;               ///< int_0^inf C(t) dt
    std::vector<double> t, C;               ///< C at the requested times (t = 0 first)
    /// Krylov: max over t of |C_m - C_{3m/4}| (dimension m vs its first three
    /// quarters), physical units; 0 if the space became invariant, NaN for
    /// time integration.
    double       C_error          = 0;
    unsigned int krylov_dimension = 0;
  };

  /// The velocity autocorrelation of \p problem's operator about its stationary
  /// state \p h (see above); C(t) at \p times (physical, > 0, increasing; may be
  /// empty). \p settings (method and tolerances; not the end time or output
  /// interval) is used by CorrelationMethod::time_integration only;
  /// \p krylov_dimension is the largest Krylov dimension.
  template <int dim>
  FeCorrelation
  fe_velocity_autocorrelation(const FokkerPlanckProblem<dim> &problem,
                              const dealii::Vector<double>   &h,
                              const std::vector<double>      &times,
                              const TimeSteppingSettings     &settings,
                              CorrelationMethod method = CorrelationMethod::krylov,
                              unsigned int      krylov_dimension = 40);

  /// Probability of the FE state \p h in each bin of the square [-L, L]^2
  /// in (V_x, V_y) (\p half_width L physical, \p n_bins per axis; bin (i, j)
  /// at i * n + j, i along V_x), the histogram layout of the Monte Carlo: in
  /// 3D the (V_x, V_y) marginal, every V_z of the domain in each bin. Each
  /// cell-bin intersection is integrated with a Gauss rule of degree + 3
  /// points per direction; the result is normalised by the FE mass on the
  /// whole domain computed with the same rule, and the last entry (index
  /// n^2) is the probability outside the square.
  template <int dim>
  std::vector<double>
  fe_bin_probabilities(const FokkerPlanckProblem<dim> &problem,
                       const dealii::Vector<double>   &h,
                       double                          half_width,
                       unsigned int                    n_bins);

  /// The marginal density of (V_x, V_y) at the physical points \p V (in 2D
  /// P itself; in 3D int P dV_z over the domain, by the Gauss rule of degree
  /// + 3 points in each cell; NaN outside the domain): what the Monte
  /// Carlo's histogram estimates.
  template <int dim>
  std::vector<double>
  fe_plane_marginal_values(const FokkerPlanckProblem<dim> &problem,
                           const dealii::Vector<double>   &h,
                           const std::vector<Vec2>        &V);

  /// P at the physical velocities \p V (physical density; NaN outside the
  /// domain).
  template <int dim>
  std::vector<double>
  fe_density_values(const FokkerPlanckProblem<dim> &problem,
                    const dealii::Vector<double>   &h,
                    const std::vector<Vec<dim>>    &V);
} // namespace granbath
