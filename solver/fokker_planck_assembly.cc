// FokkerPlanckProblem: assembly of the mass matrix and the operator K = S + U V^T from
// the effects' contributions.
#include <solver/fokker_planck.h>
#include <solver/fokker_planck_parts.h>

#include <kernels/stopwatch.h>
#include <solver/jump_assembly.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/full_matrix.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numeric>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// The gain terms of all effects, in the effects' order.
    template <int dim>
    std::vector<const GainTerm<dim> *>
    gain_terms_of(const std::vector<std::unique_ptr<Effect<dim>>> &effects)
    {
      std::vector<const GainTerm<dim> *> gains;
      for (const auto &e : effects)
        for (const GainTerm<dim> *g : e->gain_terms())
          gains.push_back(g);
      return gains;
    }

    /// J' = (tau/v_s) A P' - (tau/v_s^2) B grad' P'; r' = tau r; the gain's
    /// target is a density (P' = P v_s^d), its source a rate (tau source).
    template <int dim> struct ScaledFactors
    {
      explicit ScaledFactors(const ScaledUnits &scaled)
          : time(scaled.time), drift(scaled.time / scaled.velocity),
            diffusion(scaled.time / (scaled.velocity * scaled.velocity)),
            density(Utilities::fixed_power<dim>(scaled.velocity))
      {
      }
      const double time, drift, diffusion, density;
    };

    /// One cell's values at its quadrature points and its local matrices,
    /// allocated once.
    template <int dim> struct CellScratch
    {
      CellScratch(const FE_Q<dim>       &fe,
                  const Quadrature<dim> &quadrature,
                  const unsigned int     n_gains)
          : fe_values(fe,
                      quadrature,
                      update_values | update_gradients | update_quadrature_points |
                          update_JxW_values),
            n_q(quadrature.size()), n_dofs_cell(fe.n_dofs_per_cell()),
            cell_mass(n_dofs_cell), cell_op(n_dofs_cell), cell_c(n_dofs_cell),
            dofs(n_dofs_cell), velocities(n_q), drift_scaled(n_q),
            diffusion_scaled(n_q), w(n_q), loss(n_q),
            cell_target(n_gains, Vector<double>(n_dofs_cell)),
            cell_source(n_gains, Vector<double>(n_dofs_cell))
      {
      }

      FEValues<dim>                        fe_values;
      const unsigned int                   n_q, n_dofs_cell;
      FullMatrix<double>                   cell_mass, cell_op;
      Vector<double>                       cell_c;
      std::vector<types::global_dof_index> dofs;
      std::vector<Vec<dim>>                velocities; ///< physical
      FluxCoefficients<dim>                coefficients;
      std::vector<Tensor<1, dim>>          drift_scaled;
      std::vector<Tensor<2, dim>>          diffusion_scaled;
      std::vector<double>                  w, loss;
      std::vector<Vector<double>>          cell_target, cell_source;
    };

    /// The cell's quadrature points in physical units.
    template <int dim>
    void
    physical_velocities(const double velocity_unit, CellScratch<dim> &s)
    {
      for (unsigned int q = 0; q < s.n_q; ++q)
      {
        const Point<dim> &v = s.fe_values.quadrature_point(q);
        for (unsigned int d = 0; d < dim; ++d)
          s.velocities[q][d] = v[d] * velocity_unit;
      }
    }

    /// The effects' flux coefficients (and loss rates, where an effect has
    /// one) at the cell's quadrature points, physical units.
    template <int dim>
    void
    effect_coefficients(const std::vector<std::unique_ptr<Effect<dim>>> &effects,
                        const bool                                       has_loss,
                        CellScratch<dim>                                &s)
    {
      s.coefficients.reset(s.n_q);
      for (const auto &e : effects)
        e->add_flux_coefficients(s.velocities, s.coefficients);
      if (has_loss)
      {
        s.loss.assign(s.n_q, 0.0);
        for (const auto &e : effects)
          e->add_loss_rate(s.velocities, s.loss);
      }
    }

    /// The coefficients of the equation for the unknown h (scaled units):
    /// w, B, and A - B grad ln w, \p weight_drift adding the -B grad ln w.
    template <int dim, class Weight, class WeightDrift>
    void
    unknown_coefficients(const ScaledFactors<dim> &factors,
                         const Weight             &weight,
                         const WeightDrift        &weight_drift,
                         CellScratch<dim>         &s)
    {
      for (unsigned int q = 0; q < s.n_q; ++q)
      {
        const Point<dim> &v = s.fe_values.quadrature_point(q);
        s.w[q]              = weight(v);
        Tensor<2, dim> B;
        Tensor<1, dim> a;
        for (unsigned int i = 0; i < dim; ++i)
        {
          a[i] = factors.drift * s.coefficients.drift[q][i];
          for (unsigned int j = 0; j < dim; ++j)
            B[i][j] = factors.diffusion * s.coefficients.diffusion[q][i][j];
        }
        weight_drift(v, B, a);
        s.drift_scaled[q]     = a;
        s.diffusion_scaled[q] = B;
      }
    }

    /// The cell's parts of the gain columns U (target) and V (source).
    template <int dim>
    void
    cell_gains(const std::vector<const GainTerm<dim> *> &gains,
               const ScaledFactors<dim>                 &factors,
               CellScratch<dim>                         &s)
    {
      for (unsigned int k = 0; k < gains.size(); ++k)
      {
        s.cell_target[k] = 0;
        s.cell_source[k] = 0;
        for (unsigned int q = 0; q < s.n_q; ++q)
        {
          const double target =
              gains[k]->target(s.velocities[q]) * factors.density * s.fe_values.JxW(q);
          const double source = gains[k]->source(s.velocities[q]) * factors.time *
                                s.w[q] * s.fe_values.JxW(q);
          for (unsigned int i = 0; i < s.n_dofs_cell; ++i)
          {
            s.cell_target[k](i) += s.fe_values.shape_value(i, q) * target;
            s.cell_source[k](i) += s.fe_values.shape_value(i, q) * source;
          }
        }
      }
    }

    /// The cell's mass matrix, its part of c_i = int w phi_i, and its part
    /// of S: the fluxes' bilinear form and, with \p loss, the scaled loss
    /// rate \p time_unit r.
    template <int dim>
    void
    cell_matrices(const FEValues<dim>               &fe_values,
                  const std::vector<double>         &w,
                  const std::vector<Tensor<1, dim>> &drift_scaled,
                  const std::vector<Tensor<2, dim>> &diffusion_scaled,
                  const std::vector<double>         *loss,
                  const double                       time_unit,
                  FullMatrix<double>                &cell_mass,
                  FullMatrix<double>                &cell_op,
                  Vector<double>                    &cell_c)
    {
      const unsigned int n_dofs_cell = cell_c.size();
      cell_mass                      = 0;
      cell_op                        = 0;
      cell_c                         = 0;
      for (unsigned int q = 0; q < fe_values.n_quadrature_points; ++q)
      {
        const double wJxW = w[q] * fe_values.JxW(q);
        for (unsigned int i = 0; i < n_dofs_cell; ++i)
        {
          const double          phi_i      = fe_values.shape_value(i, q);
          const Tensor<1, dim> &grad_phi_i = fe_values.shape_grad(i, q);
          const Tensor<1, dim>  Bt_grad_i = transpose(diffusion_scaled[q]) * grad_phi_i;
          const double          a_grad_i  = drift_scaled[q] * grad_phi_i;
          cell_c(i) += phi_i * wJxW;
          for (unsigned int j = 0; j < n_dofs_cell; ++j)
          {
            const double phi_j = fe_values.shape_value(j, q);
            cell_mass(i, j) += phi_i * phi_j * wJxW;
            cell_op(i, j) +=
                (a_grad_i * phi_j - Bt_grad_i * fe_values.shape_grad(j, q)) * wJxW;
          }
        }
        if (loss != nullptr)
        {
          const double rate = time_unit * (*loss)[q] * wJxW;
          for (unsigned int i = 0; i < n_dofs_cell; ++i)
            for (unsigned int j = 0; j < n_dofs_cell; ++j)
              cell_op(i, j) -=
                  rate * fe_values.shape_value(i, q) * fe_values.shape_value(j, q);
        }
      }
    }

    /// The cell's contributions added to M, S, c, U and V.
    template <int dim>
    void
    distribute(const CellScratch<dim> &s,
               SparseMatrix<double>   &mass,
               DiscreteOperator       &op,
               Vector<double>         &mass_functional)
    {
      mass.add(s.dofs, s.cell_mass);
      op.sparse().add(s.dofs, s.cell_op);
      for (unsigned int i = 0; i < s.n_dofs_cell; ++i)
      {
        mass_functional(s.dofs[i]) += s.cell_c(i);
        for (unsigned int k = 0; k < s.cell_target.size(); ++k)
        {
          op.low_rank().U[k](s.dofs[i]) += s.cell_target[k](i);
          op.low_rank().V[k](s.dofs[i]) += s.cell_source[k](i);
        }
      }
    }
  } // namespace

  template <int dim>
  void
  FokkerPlanckProblem<dim>::assemble()
  {
    const Stopwatch                          stopwatch;
    const QGauss<dim>                        quadrature(fe.degree + 2);
    const std::vector<const GainTerm<dim> *> gains = gain_terms_of(effects);
    const ScaledFactors<dim>                 factors(scaled);
    CellScratch<dim>                         s(fe, quadrature, gains.size());
    const auto weight_at = [this](const Point<dim> &v) { return weight(v); };
    const auto weight_drift =
        [this](const Point<dim> &v, const Tensor<2, dim> &B, Tensor<1, dim> &a)
    { add_weight_drift(v, B, a); };

    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      s.fe_values.reinit(cell);
      physical_velocities(scaled.velocity, s);
      const Stopwatch coefficient_stopwatch;
      effect_coefficients(effects, combined.has_loss, s);
      coefficient_seconds += coefficient_stopwatch.seconds();
      unknown_coefficients(factors, weight_at, weight_drift, s);
      cell_gains(gains, factors, s);
      cell_matrices(s.fe_values,
                    s.w,
                    s.drift_scaled,
                    s.diffusion_scaled,
                    combined.has_loss ? &s.loss : nullptr,
                    scaled.time,
                    s.cell_mass,
                    s.cell_op,
                    s.cell_c);
      cell->get_dof_indices(s.dofs);
      distribute(s, mass, op, mass_functional);
    }
    normalise_gain();
    for (const auto &e : effects)
      if (e->jump_kernel() != nullptr)
        assemble_jump_kernel<dim>(dof_handler,
                                  fe,
                                  *e->jump_kernel(),
                                  scaled.velocity,
                                  scaled.time,
                                  weight_at,
                                  op.sparse(),
                                  scene.progress);
    if (combined.has_jump_kernel)
      prune_far_field();
    assembly_seconds = stopwatch.seconds();
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::add_weight_drift(const Point<dim>     &v,
                                             const Tensor<2, dim> &B,
                                             Tensor<1, dim>       &a) const
  {
    // A - B grad ln w, grad ln w = -(v - m_w)/s_w for the Gaussian weight
    // of mean m_w and variance s_w, g(s) (v - m_w)/s for the profile.
    if (unknown == Unknown::gaussian_ratio)
    {
      Tensor<1, dim> c;
      for (unsigned int d = 0; d < dim; ++d)
        c[d] = (v[d] - weight_mean[d]) / weight_variance;
      a += B * c;
    }
    else if (unknown == Unknown::profile_ratio)
    {
      const double s = distance<dim>(v, weight_mean);
      if (s > 0)
      {
        double g = 0;
        profile_log_weight(s, &g);
        Tensor<1, dim> c;
        for (unsigned int d = 0; d < dim; ++d)
          c[d] = -g * (v[d] - weight_mean[d]) / s;
        a += B * c;
      }
    }
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::prune_far_field()
  {
    // The jump kernel's pattern holds every cell within the kernel's reach,
    // but most far couplings carry W ~ exp(-(jump/width)^2/2): entries below
    // 1e-15 of their column's diagonal are moved onto that diagonal (the mass
    // that would jump that far stays put), which keeps every column sum, and
    // so the discrete mass, exactly as assembled, and the pattern shrinks to
    // what matters (every product and solve pays for the pattern).
    constexpr double   threshold = 1e-15;
    const unsigned int n         = dof_handler.n_dofs();
    const auto        &S         = op.sparse();
    Vector<double>     diagonal(n), moved(n);
    for (unsigned int j = 0; j < n; ++j)
      diagonal(j) = std::abs(S.diag_element(j));
    DynamicSparsityPattern dsp(n);
    for (unsigned int i = 0; i < n; ++i)
      for (auto it = S.begin(i); it != S.end(i); ++it)
      {
        const unsigned int j = it->column();
        if (near_sparsity.exists(i, j) ||
            std::abs(it->value()) > threshold * diagonal(j))
          dsp.add(i, j);
        else
          moved(j) += it->value();
      }
    SparsityPattern pruned;
    pruned.copy_from(dsp);
    n_pruned_entries = sparsity.n_nonzero_elements() - pruned.n_nonzero_elements();
    SparseMatrix<double> S_new(pruned), mass_new(pruned);
    for (unsigned int i = 0; i < n; ++i)
    {
      for (auto it = pruned.begin(i); it != pruned.end(i); ++it)
      {
        S_new.set(i, it->column(), S.el(i, it->column()));
        mass_new.set(i, it->column(), mass.el(i, it->column()));
      }
      S_new.add(i, i, moved(i));
    }
    op.sparse().clear();
    mass.clear();
    sparsity.copy_from(pruned);
    op.sparse().reinit(sparsity);
    mass.reinit(sparsity);
    for (unsigned int i = 0; i < n; ++i)
      for (auto it = S_new.begin(i); it != S_new.end(i); ++it)
      {
        op.sparse().set(i, it->column(), it->value());
        mass.set(i, it->column(), mass_new.el(i, it->column()));
      }
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::normalise_gain()
  {
    // sum_i U_ik = int target_k over the domain, 1 minus the part of the
    // target outside it. Scaling the column to sum 1 puts that part back
    // inside (in proportion to the target) and makes 1^T U V^T = V^T, the
    // column sums of the loss when the loss rate is the sum of the sources:
    // the discrete mass is then conserved to round-off.
    for (auto &u : op.low_rank().U)
    {
      const double total = u.mean_value() * u.size();
      AssertThrow(total > 0,
                  ExcMessage("a gain term's target distribution lies outside the "
                             "velocity domain; enlarge Mesh/Domain half width."));
      u /= total;
    }
  }

  // The members this file defines, for d = 2.
  template void
  FokkerPlanckProblem<2>::assemble();
  template void
  FokkerPlanckProblem<2>::add_weight_drift(const Point<2>     &v,
                                           const Tensor<2, 2> &B,
                                           Tensor<1, 2>       &a) const;
  template void
  FokkerPlanckProblem<2>::prune_far_field();
  template void
  FokkerPlanckProblem<2>::normalise_gain();
  template void
  FokkerPlanckProblem<3>::assemble();
  template void
  FokkerPlanckProblem<3>::add_weight_drift(const Point<3>     &v,
                                           const Tensor<2, 3> &B,
                                           Tensor<1, 3>       &a) const;
  template void
  FokkerPlanckProblem<3>::prune_far_field();
  template void
  FokkerPlanckProblem<3>::normalise_gain();
} // namespace granbath
