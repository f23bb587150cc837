#pragma once

/// A non-negative weighted L2 projection (docs/stability.md, "A discontinuous
/// start"): the projection of a density with a step overshoots (Gibbs) below
/// zero, and the limiter below brings it back to P >= 0 everywhere with its
/// discrete mass unchanged.
///
/// The space Q_k is spanned by the Lagrange basis phi of FE_Q and by the
/// Bernstein basis beta of FE_Bernstein, and beta_i >= 0: a function whose
/// Bernstein coefficients are >= 0 is >= 0 everywhere on every cell. With the
/// weighted mass M_ij = int w beta_i beta_j, m_i = sum_j M_ij = int w beta_i
/// and b_i = int beta_i P0 >= 0, the high-order projection u_H = M^{-1} b and
/// the lumped one u_L = b / m >= 0 differ by antidiffusive fluxes:
///   m_i u_H_i = m_i u_L_i + sum_j f_ij,  f_ij = M_ij (u_H_i - u_H_j) = -f_ji.
/// Zalesak's limiter (flux-corrected transport, Kuzmin's constrained L2
/// projection) keeps alpha_ij f_ij with alpha_ij = alpha_ji in [0, 1], as much
/// as keeps every coefficient >= 0, and repeats on what was held back.
/// The antisymmetry keeps sum_i m_i u_i = sum_i b_i: the discrete mass
/// c^T h of the Lagrange vector is the same number. Where P = w h is not
/// negative (below 1e-12 of max P) at (2 k + 1)^2 points of every cell, the
/// limiter is not applied and the projection is returned bitwise: Bernstein
/// coefficients >= 0 suffice for P >= 0 but are not needed, and a resolved
/// Gaussian start has some below 0 (-0.9% of the largest at M = 100, T = 0.3).

#include <deal.II/base/point.h>
#include <deal.II/base/quadrature.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/lac/vector.h>

#include <functional>
#include <vector>

namespace granbath
{
  struct PositiveProjectionReport
  {
    bool limited = false; ///< false: the projection was >= -1e-12 max P where sampled
    /// min P / max P of the projection, sampled on (2 degree + 1)^2 points a cell.
    double min_P_over_max_P_before = 0;
    /// Where it was limited: the high-order projection's negative Bernstein
    /// coefficients, min over max, and the limiter's passes.
    unsigned int negative_coefficients = 0;
    unsigned int iterations            = 0;
    double       min_relative_before   = 0;
    /// The share of the antidiffusive flux (sum |f_ij|) that was held back.
    double flux_held_back = 0;
    /// Set by FokkerPlanckProblem::initial_condition(): T_tr of the initial
    /// density itself (its moments by the projection's rule), to compare with
    /// the projection's.
    double T_tr_function = 0;
  };

  /// \p h: the Lagrange coefficients on \p dof_handler (FE_Q) of the weighted
  /// L2 projection M h = b; \p weight the unknown's weight w (P = w h);
  /// \p mass_quadrature the rule of the problem's mass matrix (so that m_i is
  /// the problem's c_i in the Bernstein basis); \p cell_rhs the local
  /// b_k = int phi_k P0 of every active cell, in the cells' order, n_dofs_per_cell
  /// each (the Bernstein b_i = int beta_i P0 follow from them exactly).
  /// Returns h itself if P = w h >= -1e-12 max P where sampled, else the
  /// limited projection (Bernstein coefficients >= 0: P >= 0 everywhere).
  template <int dim>
  dealii::Vector<double>
  positive_projection(const dealii::DoFHandler<dim> &dof_handler,
                      const dealii::Vector<double>  &h,
                      const std::function<double(const dealii::Point<dim> &)> &weight,
                      const dealii::Quadrature<dim> &mass_quadrature,
                      const std::vector<double>     &cell_rhs,
                      PositiveProjectionReport      *report = nullptr);
} // namespace granbath
