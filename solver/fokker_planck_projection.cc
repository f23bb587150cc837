// FokkerPlanckProblem: projection of the initial condition and of any density onto the
// mesh.
#include <solver/fokker_planck.h>
#include <solver/fokker_planck_parts.h>

#include <solver/positive_projection.h>

#include <deal.II/base/function_parser.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/full_matrix.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace granbath
{
  using namespace dealii;

  template <int dim>
  std::function<double(const Point<dim> &)>
  FokkerPlanckProblem<dim>::initial_density() const
  {
    // P0' in scaled units.
    const auto &ic = scene.initial;
    if (ic.type == InitialConditionSettings::Type::gaussian)
    {
      Vec<dim> mean;
      for (unsigned int d = 0; d < dim; ++d)
        mean[d] = ic.mean[d] / scaled.velocity;
      const double variance = ic.temperature / scaled.T_ref;
      return [mean, variance](const Point<dim> &v)
      { return gaussian<dim>(v, mean, variance); };
    }
    else
    {
      const auto   parsed = parse_initial_function<dim>(ic);
      const double vs     = scaled.velocity;
      return [parsed, vs](const Point<dim> &v)
      {
        Point<dim> V;
        for (unsigned int d = 0; d < dim; ++d)
          V[d] = v[d] * vs;
        return parsed->value(V);
      };
    }
  }

  namespace
  {
    /// Points, weights and P0 values of a composite rule on the unit cell.
    template <int dim> struct CellRule
    {
      std::vector<Point<dim>> points;
      std::vector<double>     weights, values;
    };

    /// The rule for int phi_i P0 on one cell where P0 may have a step (a
    /// function initial condition): the cube [lo, lo + side]^d of the unit
    /// cell, whose integral by the Gauss rule \p base is \p integral, is
    /// compared with the sum over its 2^d children by the same rule; where
    /// they differ by more than \p tolerance times the square's area the
    /// quarters are split again, down to \p max_depth levels or until
    /// \p budget evaluations of P0 are spent. Gauss on a cell a step crosses
    /// errs by about the step times the cut part of the cell: each level halves
    /// that (docs/stability.md, "A discontinuous start").
    template <int dim>
    void
    refine_rule(const std::function<double(const Point<dim> &)> &p0_unit,
                const Quadrature<dim>                           &base,
                const Point<dim>                                &lo,
                const double                                     side,
                const double                                     integral,
                const unsigned int                               depth,
                const unsigned int                               max_depth,
                const double                                     tolerance,
                std::size_t                                     &budget,
                CellRule<dim>                                   &rule)
    {
      constexpr unsigned int n_children = 1u << dim;
      // side^d, the cube's volume.
      double volume = 1;
      for (unsigned int d = 0; d < dim; ++d)
        volume *= side;
      const unsigned int                 nq = base.size();
      CellRule<dim>                      quarters;
      std::array<double, n_children>     I{};
      std::array<Point<dim>, n_children> corner;
      for (unsigned int c = 0; c < n_children; ++c)
      {
        Point<dim> offset;
        for (unsigned int d = 0; d < dim; ++d)
          offset[d] = ((c >> d) & 1u) * side / 2;
        corner[c] = lo + offset;
        for (unsigned int q = 0; q < nq; ++q)
        {
          const Point<dim> x = corner[c] + (side / 2) * base.point(q);
          double           w = base.weight(q);
          for (unsigned int d = 0; d < dim; ++d)
            w *= side;
          w /= n_children;
          const double value = p0_unit(x);
          quarters.points.push_back(x);
          quarters.weights.push_back(w);
          quarters.values.push_back(value);
          I[c] += w * value;
        }
      }
      budget -= std::min<std::size_t>(budget, n_children * nq);
      double sum = 0;
      for (const double part : I)
        sum += part;
      double allowed = tolerance;
      for (unsigned int d = 0; d < dim; ++d)
        allowed *= side;
      if (depth + 1 >= max_depth || budget == 0 || std::abs(sum - integral) <= allowed)
      {
        rule.points.insert(
            rule.points.end(), quarters.points.begin(), quarters.points.end());
        rule.weights.insert(
            rule.weights.end(), quarters.weights.begin(), quarters.weights.end());
        rule.values.insert(
            rule.values.end(), quarters.values.begin(), quarters.values.end());
        return;
      }
      for (unsigned int c = 0; c < n_children; ++c)
        refine_rule<dim>(p0_unit,
                         base,
                         corner[c],
                         side / 2,
                         I[c],
                         depth + 1,
                         max_depth,
                         tolerance,
                         budget,
                         rule);
    }

    /// The right-hand side b_i = int phi_i P0' of the initial projection,
    /// each cell's local b in the cells' order (positive_projection's
    /// cell_rhs), and what the checks and T_tr of P0 need.
    template <int dim> struct InitialRhs
    {
      explicit InitialRhs(const unsigned int n_dofs) : rhs(n_dofs)
      {
      }

      void
      check(const double value)
      {
        AssertThrow(std::isfinite(value),
                    ExcMessage("Initial condition/Function expression is not finite "
                               "somewhere on the velocity domain."));
        min_value = std::min(min_value, value);
      }

      void
      add_moments(const Point<dim> &v, const double P_dv)
      {
        moments[0] += P_dv;
        for (unsigned int d = 0; d < dim; ++d)
          moments[1 + d] += v[d] * P_dv;
        moments[dim + 1] += v.norm_square() * P_dv;
      }

      void
      add_cell(const std::vector<types::global_dof_index> &dofs,
               const Vector<double>                       &cell_rhs)
      {
        for (unsigned int i = 0; i < cell_rhs.size(); ++i)
        {
          rhs(dofs[i]) += cell_rhs(i);
          all_cell_rhs.push_back(cell_rhs(i));
        }
      }

      /// Divides b by sum_i b_i, the discrete mass c^T h of the projection
      /// (c = M 1): the mass is then 1 to round-off.
      void
      normalise()
      {
        const double discrete = std::accumulate(rhs.begin(), rhs.end(), 0.0);
        rhs /= discrete;
        for (auto &b : all_cell_rhs)
          b /= discrete;
      }

      Vector<double>              rhs;
      std::vector<double>         all_cell_rhs;
      double                      total = 0, min_value = 0;
      std::array<double, dim + 2> moments{}; ///< int P0 (1, v_1, ..., v_dim, |v|^2)
    };

    /// A smooth P0: the Gauss rule \p quadrature on each cell.
    template <int dim>
    void
    smooth_rhs(const FiniteElement<dim>                        &fe,
               const DoFHandler<dim>                           &dof_handler,
               const Quadrature<dim>                           &quadrature,
               const std::function<double(const Point<dim> &)> &p0,
               InitialRhs<dim>                                 &r)
    {
      const unsigned int                   n_cell = fe.n_dofs_per_cell();
      Vector<double>                       cell_rhs(n_cell);
      std::vector<types::global_dof_index> dofs(n_cell);
      FEValues<dim>                        fe_values(
          fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
      for (const auto &cell : dof_handler.active_cell_iterators())
      {
        fe_values.reinit(cell);
        cell_rhs = 0;
        for (unsigned int q = 0; q < quadrature.size(); ++q)
        {
          const double value = p0(fe_values.quadrature_point(q));
          r.check(value);
          r.total += value * fe_values.JxW(q);
          r.add_moments(fe_values.quadrature_point(q), value * fe_values.JxW(q));
          for (unsigned int i = 0; i < n_cell; ++i)
            cell_rhs(i) += fe_values.shape_value(i, q) * value * fe_values.JxW(q);
        }
        cell->get_dof_indices(dofs);
        r.add_cell(dofs, cell_rhs);
      }
    }

    /// The cells are boxes (meshes/velocity_mesh.h): x_d = v0_d + xi_d
    /// (v_(2^d)_d - v0_d), vertex 2^d being vertex 0's neighbour along axis
    /// d; JxW = weight * |cell|.
    template <int dim, class Cell>
    Point<dim>
    to_real(const Cell &cell, const Point<dim> &xi)
    {
      const Point<dim> v0 = cell->vertex(0);
      Point<dim>       x;
      for (unsigned int d = 0; d < dim; ++d)
        x[d] = v0[d] + xi[d] * (cell->vertex(1u << d)[d] - v0[d]);
      return x;
    }

    /// A P0 that may have steps: each cell's rule is refined where its
    /// quarters disagree (refine_rule), to 1e-13 of max P0 (on the Gauss
    /// points) per unit of the cell's volume, 8 levels at most (1/256 of the
    /// cell's width), and 2e7 evaluations of P0 in all.
    template <int dim>
    void
    stepped_rhs(const FE_Q<dim>                                 &fe,
                const DoFHandler<dim>                           &dof_handler,
                const Quadrature<dim>                           &quadrature,
                const std::function<double(const Point<dim> &)> &p0,
                InitialRhs<dim>                                 &r)
    {
      double max_value = 0;
      for (const auto &cell : dof_handler.active_cell_iterators())
        for (unsigned int q = 0; q < quadrature.size(); ++q)
        {
          const double value = p0(to_real<dim>(cell, quadrature.point(q)));
          r.check(value);
          max_value = std::max(max_value, value);
        }
      const unsigned int                   n_cell = fe.n_dofs_per_cell();
      Vector<double>                       cell_rhs(n_cell);
      std::vector<types::global_dof_index> dofs(n_cell);
      constexpr unsigned int               max_depth = 8;
      std::size_t                          budget    = 20'000'000;
      for (const auto &cell : dof_handler.active_cell_iterators())
      {
        const auto p0_unit = [&](const Point<dim> &xi)
        { return p0(to_real<dim>(cell, xi)); };
        double integral = 0;
        for (unsigned int q = 0; q < quadrature.size(); ++q)
          integral += quadrature.weight(q) * p0_unit(quadrature.point(q));
        CellRule<dim> rule;
        refine_rule<dim>(p0_unit,
                         quadrature,
                         Point<dim>(),
                         1.0,
                         integral,
                         0,
                         max_depth,
                         1e-13 * max_value,
                         budget,
                         rule);
        const double area = cell->measure();
        cell_rhs          = 0;
        for (unsigned int q = 0; q < rule.points.size(); ++q)
        {
          r.check(rule.values[q]);
          const double value = rule.values[q] * rule.weights[q] * area;
          r.total += value;
          r.add_moments(to_real<dim>(cell, rule.points[q]), value);
          for (unsigned int i = 0; i < n_cell; ++i)
            cell_rhs(i) += fe.shape_value(i, rule.points[q]) * value;
        }
        cell->get_dof_indices(dofs);
        r.add_cell(dofs, cell_rhs);
      }
    }
  } // namespace

  template <int dim>
  Vector<double>
  FokkerPlanckProblem<dim>::initial_condition() const
  {
    // Weighted L2 projection M h0 = int phi_i P0'.
    const auto       &ic = scene.initial;
    const auto        p0 = initial_density();
    const QGauss<dim> quadrature(fe.degree + 3);
    InitialRhs<dim>   r(dof_handler.n_dofs());
    if (ic.type == InitialConditionSettings::Type::gaussian)
      smooth_rhs<dim>(fe, dof_handler, quadrature, p0, r);
    else
      stepped_rhs<dim>(fe, dof_handler, quadrature, p0, r);
    AssertThrow(r.min_value >= 0 && r.total > 0,
                ExcMessage("Initial condition: the distribution must be non-negative "
                           "with positive mass on the domain."));
    // The Gaussian keeps its (domain-truncated) mass; a function is
    // normalised to discrete mass 1.
    if (ic.type == InitialConditionSettings::Type::function)
      r.normalise();
    // A step in P0 overshoots below 0 (Gibbs): limit to P >= 0 with the mass
    // kept (solver/positive_projection.h); a non-negative projection is returned
    // as it is.
    auto h = positive_projection<dim>(
        dof_handler,
        solve_mass(r.rhs),
        [this](const Point<dim> &v) { return weight(v); },
        QGauss<dim>(fe.degree + 2),
        r.all_cell_rhs,
        &initial_projection);
    const auto &moments = r.moments;
    double      c2      = moments[dim + 1] / moments[0];
    for (unsigned int d = 0; d < dim; ++d)
    {
      const double mean = moments[1 + d] / moments[0];
      c2 -= mean * mean;
    }
    initial_projection.T_tr_function = scaled.T_ref * c2 / dim;
    return h;
  }

  template <int dim>
  Vector<double>
  FokkerPlanckProblem<dim>::project_density(
      const std::function<double(const Point<dim> &)> &p,
      const unsigned int                               n_points) const
  {
    const QGauss<dim> quadrature(n_points);
    FEValues<dim>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    Vector<double> rhs(dof_handler.n_dofs()), cell_rhs(fe.n_dofs_per_cell());
    std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      cell_rhs = 0;
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const double value = p(fe_values.quadrature_point(q)) * fe_values.JxW(q);
        for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
          cell_rhs(i) += fe_values.shape_value(i, q) * value;
      }
      cell->get_dof_indices(dofs);
      for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
        rhs(dofs[i]) += cell_rhs(i);
    }
    return solve_mass(rhs);
  }

  // The members this file defines, for d = 2.
  template std::function<double(const Point<2> &)>
  FokkerPlanckProblem<2>::initial_density() const;
  template Vector<double>
  FokkerPlanckProblem<2>::initial_condition() const;
  template Vector<double>
  FokkerPlanckProblem<2>::project_density(
      const std::function<double(const Point<2> &)> &p,
      const unsigned int                             n_points) const;
  template std::function<double(const Point<3> &)>
  FokkerPlanckProblem<3>::initial_density() const;
  template Vector<double>
  FokkerPlanckProblem<3>::initial_condition() const;
  template Vector<double>
  FokkerPlanckProblem<3>::project_density(
      const std::function<double(const Point<3> &)> &p,
      const unsigned int                             n_points) const;
} // namespace granbath
