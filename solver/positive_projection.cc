#include "positive_projection.h"

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_bernstein.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>

#include <algorithm>
#include <cmath>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// min P / max P of P = w h sampled at 2 degree + 1 points per direction
    /// of every cell (its nodes and edges included); 0 where max P <= 0.
    template <int dim>
    double
    sampled_min_over_max(const DoFHandler<dim>                           &dof_handler,
                         const Vector<double>                            &h,
                         const std::function<double(const Point<dim> &)> &weight)
    {
      const FiniteElement<dim> &fe = dof_handler.get_fe();
      const QIterated<dim>      points(QTrapezoid<1>(), 2 * fe.degree);
      FEValues<dim>       values(fe, points, update_values | update_quadrature_points);
      std::vector<double> h_q(points.size());
      double              lo = 0, hi = 0;
      for (const auto &cell : dof_handler.active_cell_iterators())
      {
        values.reinit(cell);
        values.get_function_values(h, h_q);
        for (unsigned int q = 0; q < points.size(); ++q)
        {
          const double P = weight(values.quadrature_point(q)) * h_q[q];
          lo             = std::min(lo, P);
          hi             = std::max(hi, P);
        }
      }
      return hi > 0 ? lo / hi : 0;
    }

    /// Lagrange values = B * Bernstein coefficients, B_ki = beta_i(x_k) at the
    /// FE_Q support points (the same on every cell).
    template <int dim>
    FullMatrix<double>
    bernstein_to_lagrange(const FiniteElement<dim> &fe_q, const FE_Bernstein<dim> &fe_b)
    {
      const unsigned int n_cell = fe_q.n_dofs_per_cell();
      FullMatrix<double> B(n_cell, n_cell);
      const auto        &x = fe_q.get_unit_support_points();
      for (unsigned int k = 0; k < n_cell; ++k)
        for (unsigned int i = 0; i < n_cell; ++i)
          B(k, i) = fe_b.shape_value(i, x[k]);
      return B;
    }

    /// Cell by cell from one basis to the other (the same polynomials, so the
    /// shared coefficients agree between neighbours).
    template <int dim>
    void
    change_basis(const DoFHandler<dim>    &from,
                 const Vector<double>     &in,
                 const FullMatrix<double> &matrix,
                 const DoFHandler<dim>    &to,
                 Vector<double>           &out)
    {
      const unsigned int n_cell = from.get_fe().n_dofs_per_cell();
      Vector<double>     local_in(n_cell), local_out(n_cell);
      auto               cell_to = to.begin_active();
      for (const auto &cell : from.active_cell_iterators())
      {
        cell->get_dof_values(in, local_in);
        matrix.vmult(local_out, local_in);
        cell_to->set_dof_values(local_out, out);
        ++cell_to;
      }
    }

    /// The report's count of negative coefficients of \p u_high and their
    /// smallest over the largest |coefficient|.
    void
    report_negative_coefficients(const Vector<double>     &u_high,
                                 PositiveProjectionReport &r)
    {
      const double max_coefficient = u_high.linfty_norm();
      double       min_coefficient = 0;
      for (unsigned int i = 0; i < u_high.size(); ++i)
        if (u_high(i) < 0)
        {
          ++r.negative_coefficients;
          min_coefficient = std::min(min_coefficient, u_high(i));
        }
      r.min_relative_before =
          max_coefficient > 0 ? min_coefficient / max_coefficient : 0;
    }

    /// The weighted Bernstein mass on the problem's rule, and b_i = int beta_i P0
    /// = sum_k B_ki int phi_k P0 (beta_i = sum_k beta_i(x_k) phi_k on a cell).
    template <int dim>
    void
    assemble_bernstein_system(const DoFHandler<dim>                           &dof_b,
                              const std::function<double(const Point<dim> &)> &weight,
                              const Quadrature<dim>     &mass_quadrature,
                              const std::vector<double> &cell_rhs,
                              const FullMatrix<double>  &B,
                              SparseMatrix<double>      &mass,
                              Vector<double>            &b)
    {
      const unsigned int                   n_cell = dof_b.get_fe().n_dofs_per_cell();
      FEValues<dim>                        mass_values(dof_b.get_fe(),
                                mass_quadrature,
                                update_values | update_quadrature_points |
                                    update_JxW_values);
      FullMatrix<double>                   cell_mass(n_cell);
      Vector<double>                       lagrange_rhs(n_cell), bernstein_rhs(n_cell);
      std::vector<types::global_dof_index> dofs(n_cell);
      std::size_t                          offset = 0;
      for (const auto &cell : dof_b.active_cell_iterators())
      {
        mass_values.reinit(cell);
        cell_mass = 0;
        for (unsigned int q = 0; q < mass_quadrature.size(); ++q)
        {
          const double wJxW =
              weight(mass_values.quadrature_point(q)) * mass_values.JxW(q);
          for (unsigned int i = 0; i < n_cell; ++i)
            for (unsigned int j = 0; j < n_cell; ++j)
              cell_mass(i, j) +=
                  mass_values.shape_value(i, q) * mass_values.shape_value(j, q) * wJxW;
        }
        for (unsigned int k = 0; k < n_cell; ++k)
          lagrange_rhs(k) = cell_rhs[offset + k];
        offset += n_cell;
        B.Tvmult(bernstein_rhs, lagrange_rhs);
        cell->get_dof_indices(dofs);
        mass.add(dofs, cell_mass);
        for (unsigned int i = 0; i < n_cell; ++i)
          b(dofs[i]) += bernstein_rhs(i);
      }
    }

    /// The antidiffusive fluxes f_ij = M_ij (u_H_i - u_H_j) between
    /// coefficients of positive lumped mass; returns sum |f_ij|.
    double
    antidiffusive_fluxes(const SparseMatrix<double> &mass,
                         const Vector<double>       &m,
                         const Vector<double>       &u_high,
                         SparseMatrix<double>       &flux)
    {
      double total_flux = 0;
      for (unsigned int i = 0; i < mass.m(); ++i)
        for (auto it = mass.begin(i); it != mass.end(i); ++it)
        {
          const unsigned int j = it->column();
          if (j == i || m(i) <= 0 || m(j) <= 0)
            continue;
          const double f = it->value() * (u_high(i) - u_high(j));
          flux.set(i, j, f);
          total_flux += std::abs(f);
        }
      return total_flux;
    }

    /// Zalesak's limiter, repeated on what is held back: adds to the lumped
    /// \p u as much of \p flux as keeps every m_i u_i >= 0; \p flux keeps
    /// the rest. Returns sum |f_ij| of the rest.
    double
    limit_fluxes(const Vector<double>     &m,
                 const double              total_flux,
                 SparseMatrix<double>     &flux,
                 Vector<double>           &u,
                 PositiveProjectionReport &r)
    {
      const unsigned int     n = m.size();
      Vector<double>         ratio(n);
      double                 left       = total_flux;
      constexpr unsigned int max_passes = 100;
      while (r.iterations < max_passes && left > 1e-14 * total_flux)
      {
        ++r.iterations;
        // R_i = min(1, m_i u_i / -P_i), P_i the sum of i's negative fluxes.
        for (unsigned int i = 0; i < n; ++i)
        {
          double negative = 0;
          for (auto it = flux.begin(i); it != flux.end(i); ++it)
            negative += std::min(static_cast<double>(it->value()), 0.0);
          ratio(i) = negative < 0 ? std::min(1.0, m(i) * u(i) / -negative) : 1.0;
        }
        // alpha_ij = R_j where f_ij > 0 (it lowers u_j), R_i where f_ij < 0:
        // the same number for f_ji = -f_ij, so the flux stays antisymmetric.
        double applied = 0;
        left           = 0;
        for (unsigned int i = 0; i < n; ++i)
        {
          double change = 0;
          for (auto it = flux.begin(i); it != flux.end(i); ++it)
          {
            const double f     = it->value();
            const double alpha = f > 0 ? ratio(it->column()) : ratio(i);
            change += alpha * f;
            it->value() = (1 - alpha) * f;
            applied += std::abs(alpha * f);
            left += std::abs(it->value());
          }
          if (m(i) > 0)
            u(i) += change / m(i);
        }
        if (applied <= 1e-3 * left)
          break; // the rest is held back by coefficients at 0
      }
      return left;
    }
  } // namespace

  template <int dim>
  Vector<double>
  positive_projection(const DoFHandler<dim>                           &dof_handler,
                      const Vector<double>                            &h,
                      const std::function<double(const Point<dim> &)> &weight,
                      const Quadrature<dim>                           &mass_quadrature,
                      const std::vector<double>                       &cell_rhs,
                      PositiveProjectionReport                        *report)
  {
    PositiveProjectionReport  local_report;
    PositiveProjectionReport &r = report != nullptr ? *report : local_report;
    r                           = PositiveProjectionReport();

    // Where P = w h is not negative (below 1e-12 of max P) the projection is
    // returned as it is.
    r.min_P_over_max_P_before = sampled_min_over_max(dof_handler, h, weight);
    if (!(r.min_P_over_max_P_before < -1e-12))
      return h;
    r.limited = true;

    const FiniteElement<dim> &fe_q = dof_handler.get_fe();
    const FE_Bernstein<dim>   fe_b(fe_q.degree);
    DoFHandler<dim>           dof_b(dof_handler.get_triangulation());
    dof_b.distribute_dofs(fe_b);
    const unsigned int n = dof_b.n_dofs();

    const FullMatrix<double> B = bernstein_to_lagrange(fe_q, fe_b);
    FullMatrix<double>       B_inverse(B.m(), B.n());
    B_inverse.invert(B);
    Vector<double> u_high(n);
    change_basis(dof_handler, h, B_inverse, dof_b, u_high);
    report_negative_coefficients(u_high, r);

    DynamicSparsityPattern dsp(n);
    DoFTools::make_sparsity_pattern(dof_b, dsp);
    SparsityPattern pattern;
    pattern.copy_from(dsp);
    SparseMatrix<double> mass(pattern);
    Vector<double>       b(n);
    assemble_bernstein_system(dof_b, weight, mass_quadrature, cell_rhs, B, mass, b);

    // Lumped projection u_L = b / m >= 0 (beta_i >= 0, P0 >= 0); where the
    // weight underflows (m_i = 0) the coefficient is 0 and takes no flux.
    Vector<double> m(n), u(n);
    for (unsigned int i = 0; i < n; ++i)
    {
      for (auto it = mass.begin(i); it != mass.end(i); ++it)
        m(i) += it->value();
      u(i) = m(i) > 0 ? std::max(b(i), 0.0) / m(i) : 0.0;
    }

    SparseMatrix<double> flux(pattern);
    const double         total_flux = antidiffusive_fluxes(mass, m, u_high, flux);
    const double         left       = limit_fluxes(m, total_flux, flux, u, r);
    r.flux_held_back                = total_flux > 0 ? left / total_flux : 0;
    // m_i u_i >= 0 up to round-off in the sums: clip that round-off.
    for (unsigned int i = 0; i < n; ++i)
      u(i) = std::max(u(i), 0.0);

    Vector<double> limited(h.size());
    change_basis(dof_b, u, B, dof_handler, limited);
    return limited;
  }

  template Vector<double>
  positive_projection<2>(const DoFHandler<2> &,
                         const Vector<double> &,
                         const std::function<double(const Point<2> &)> &,
                         const Quadrature<2> &,
                         const std::vector<double> &,
                         PositiveProjectionReport *);
  template Vector<double>
  positive_projection<3>(const DoFHandler<3> &,
                         const Vector<double> &,
                         const std::function<double(const Point<3> &)> &,
                         const Quadrature<3> &,
                         const std::vector<double> &,
                         PositiveProjectionReport *);
} // namespace granbath
