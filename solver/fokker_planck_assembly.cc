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

  void
  FokkerPlanckProblem::assemble()
  {
    const Stopwatch    stopwatch;
    const QGauss<2>    quadrature(fe.degree + 2);
    FEValues<2>        fe_values(fe,
                          quadrature,
                          update_values | update_gradients | update_quadrature_points |
                              update_JxW_values);
    const unsigned int n_q = quadrature.size(), n_dofs_cell = fe.n_dofs_per_cell();
    FullMatrix<double> cell_mass(n_dofs_cell), cell_op(n_dofs_cell);
    Vector<double>     cell_c(n_dofs_cell);
    std::vector<types::global_dof_index> dofs(n_dofs_cell);
    std::vector<Vec2>                    velocities(n_q);
    FluxCoefficients                     coefficients;
    std::vector<Tensor<1, 2>>            drift_scaled(n_q);
    std::vector<Tensor<2, 2>>            diffusion_scaled(n_q);
    std::vector<double>                  w(n_q), loss(n_q);
    std::vector<const GainTerm *>        gains;
    for (const auto &e : effects)
      for (const GainTerm *g : e->gain_terms())
        gains.push_back(g);
    const unsigned int          n_gains = gains.size();
    std::vector<Vector<double>> cell_target(n_gains, Vector<double>(n_dofs_cell)),
        cell_source(n_gains, Vector<double>(n_dofs_cell));

    // J' = (tau/v_s) A P' - (tau/v_s^2) B grad' P'; r' = tau r; the gain's
    // target is a density (P' = P v_s^2), its source a rate (tau source).
    const double drift_factor     = scaled.time / scaled.velocity;
    const double diffusion_factor = scaled.time / (scaled.velocity * scaled.velocity);
    const double density_factor   = scaled.velocity * scaled.velocity;

    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      for (unsigned int q = 0; q < n_q; ++q)
      {
        const Point<2> &v = fe_values.quadrature_point(q);
        velocities[q]     = {{v[0] * scaled.velocity, v[1] * scaled.velocity}};
      }
      const Stopwatch coefficient_stopwatch;
      coefficients.reset(n_q);
      for (const auto &e : effects)
        e->add_flux_coefficients(velocities, coefficients);
      if (combined.has_loss)
      {
        loss.assign(n_q, 0.0);
        for (const auto &e : effects)
          e->add_loss_rate(velocities, loss);
      }
      coefficient_seconds += coefficient_stopwatch.seconds();

      for (unsigned int q = 0; q < n_q; ++q)
      {
        const Point<2> &v = fe_values.quadrature_point(q);
        w[q]              = weight(v);
        Tensor<2, 2> B;
        Tensor<1, 2> a;
        for (unsigned int i = 0; i < 2; ++i)
        {
          a[i] = drift_factor * coefficients.drift[q][i];
          for (unsigned int j = 0; j < 2; ++j)
            B[i][j] = diffusion_factor * coefficients.diffusion[q][i][j];
        }
        // A - B grad ln w, grad ln w = -(v - m_w)/s_w for the Gaussian weight
        // of mean m_w and variance s_w, g(s) (v - m_w)/s for the profile.
        if (unknown == Unknown::gaussian_ratio)
        {
          Tensor<1, 2> c;
          c[0] = (v[0] - weight_mean[0]) / weight_variance;
          c[1] = (v[1] - weight_mean[1]) / weight_variance;
          a += B * c;
        }
        else if (unknown == Unknown::profile_ratio)
        {
          const double dx = v[0] - weight_mean[0], dy = v[1] - weight_mean[1];
          const double s = std::hypot(dx, dy);
          if (s > 0)
          {
            double g = 0;
            profile_log_weight(s, &g);
            Tensor<1, 2> c;
            c[0] = -g * dx / s;
            c[1] = -g * dy / s;
            a += B * c;
          }
        }
        drift_scaled[q]     = a;
        diffusion_scaled[q] = B;
      }

      cell_mass = 0;
      cell_op   = 0;
      cell_c    = 0;
      for (unsigned int k = 0; k < n_gains; ++k)
      {
        cell_target[k] = 0;
        cell_source[k] = 0;
        for (unsigned int q = 0; q < n_q; ++q)
        {
          const double target =
              gains[k]->target(velocities[q]) * density_factor * fe_values.JxW(q);
          const double source =
              gains[k]->source(velocities[q]) * scaled.time * w[q] * fe_values.JxW(q);
          for (unsigned int i = 0; i < n_dofs_cell; ++i)
          {
            cell_target[k](i) += fe_values.shape_value(i, q) * target;
            cell_source[k](i) += fe_values.shape_value(i, q) * source;
          }
        }
      }
      for (unsigned int q = 0; q < n_q; ++q)
      {
        const double wJxW = w[q] * fe_values.JxW(q);
        for (unsigned int i = 0; i < n_dofs_cell; ++i)
        {
          const double        phi_i      = fe_values.shape_value(i, q);
          const Tensor<1, 2> &grad_phi_i = fe_values.shape_grad(i, q);
          const Tensor<1, 2>  Bt_grad_i  = transpose(diffusion_scaled[q]) * grad_phi_i;
          const double        a_grad_i   = drift_scaled[q] * grad_phi_i;
          cell_c(i) += phi_i * wJxW;
          for (unsigned int j = 0; j < n_dofs_cell; ++j)
          {
            const double phi_j = fe_values.shape_value(j, q);
            cell_mass(i, j) += phi_i * phi_j * wJxW;
            cell_op(i, j) +=
                (a_grad_i * phi_j - Bt_grad_i * fe_values.shape_grad(j, q)) * wJxW;
          }
        }
        if (combined.has_loss)
        {
          const double rate = scaled.time * loss[q] * wJxW;
          for (unsigned int i = 0; i < n_dofs_cell; ++i)
            for (unsigned int j = 0; j < n_dofs_cell; ++j)
              cell_op(i, j) -=
                  rate * fe_values.shape_value(i, q) * fe_values.shape_value(j, q);
        }
      }
      cell->get_dof_indices(dofs);
      mass.add(dofs, cell_mass);
      op.sparse().add(dofs, cell_op);
      for (unsigned int i = 0; i < n_dofs_cell; ++i)
      {
        mass_functional(dofs[i]) += cell_c(i);
        for (unsigned int k = 0; k < n_gains; ++k)
        {
          op.low_rank().U[k](dofs[i]) += cell_target[k](i);
          op.low_rank().V[k](dofs[i]) += cell_source[k](i);
        }
      }
    }
    normalise_gain();
    for (const auto &e : effects)
      if (e->jump_kernel() != nullptr)
        assemble_jump_kernel(
            dof_handler,
            fe,
            *e->jump_kernel(),
            scaled.velocity,
            scaled.time,
            [this](const Point<2> &v) { return weight(v); },
            op.sparse(),
            scene.progress);
    if (combined.has_jump_kernel)
      prune_far_field();
    assembly_seconds = stopwatch.seconds();
  }

  void
  FokkerPlanckProblem::prune_far_field()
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

  void
  FokkerPlanckProblem::normalise_gain()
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
} // namespace granbath
