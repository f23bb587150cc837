#include "jump_assembly_parts.h"

#include <deal.II/fe/fe_values.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace granbath
{
  using namespace dealii;
  using jump_assembly::cell_box;
  using jump_assembly::cell_reach;
  using jump_assembly::GaussTables;
  using jump_assembly::outer_rule;
  using jump_assembly::TensorBasis;
  using jump_assembly::TensorGrid;

  namespace
  {
    // Inner rule (measured in docs/effect_boltzmann.md, "Where the error
    // came from"): the angular rule is what limits the accuracy, and only
    // near the source point, where W's dependence on the direction of the
    // jump (D = 0) meets the cell's edges: the cell holding the source point
    // gets 32 points per angular segment, the cells within half a cell of it
    // 16, the rest 6.
    constexpr unsigned int n_radial        = 6;  ///< Gauss points per radial panel
    constexpr unsigned int n_angular_own   = 32; ///< per segment, the source's cell
    constexpr unsigned int n_angular_close = 16; ///< cells within half a cell
    constexpr unsigned int n_angular_min   = 6;  ///< per segment, other cells
    constexpr double       close_fraction  = 0.5;
    /// Everything one thread needs.
    struct Worker
    {
      const TensorGrid<2>  &grid;
      const TensorBasis<2> &basis;
      const JumpKernel<2>  &kernel;
      double                vu, kernel_scale; ///< velocity unit; tau vu^2
      double                width;            ///< the kernel's, scaled
      const std::function<double(const Point<2> &)> &unknown_weight; ///< w
      GaussTables                                    gauss;
      std::vector<double>                            phi;
      unsigned long                                  evaluations = 0;

      /// Add to g (indexed through row_of) the integral over the target cell
      /// (ix, iy) within radius R of v of W' phi_i, and return the integral
      /// of W' there.
      double
      target_cell(const Point<2>                       &v,
                  const Vec2                           &V,
                  const unsigned int                    ix,
                  const unsigned int                    iy,
                  const double                          R,
                  const unsigned int                    n_full,
                  const std::vector<int>               &row_of,
                  std::vector<double>                  &g,
                  std::vector<types::global_dof_index> &dofs)
      {
        const auto  &x = grid.axes[0], &y = grid.axes[1];
        const double x0 = x[ix], x1 = x[ix + 1], y0 = y[iy], y1 = y[iy + 1];
        // Nearest point of the cell: beyond the reach nothing to do.
        const double dx = std::max({x0 - v[0], 0.0, v[0] - x1});
        const double dy = std::max({y0 - v[1], 0.0, v[1] - y1});
        if (dx * dx + dy * dy >= R * R)
          return 0.0;
        const auto &cell = grid.at({{ix, iy}});
        cell->get_dof_indices(dofs);

        const bool inside     = dx == 0.0 && dy == 0.0;
        double     corners[4] = {std::atan2(y0 - v[1], x0 - v[0]),
                                 std::atan2(y0 - v[1], x1 - v[0]),
                                 std::atan2(y1 - v[1], x1 - v[0]),
                                 std::atan2(y1 - v[1], x0 - v[0])};
        std::vector<std::pair<double, double>> segments;
        if (inside)
        {
          std::sort(corners, corners + 4);
          for (unsigned int k = 0; k < 4; ++k)
            segments.emplace_back(corners[k],
                                  k < 3 ? corners[k + 1] : corners[0] + 2 * M_PI);
        }
        else
        {
          const double centre =
              std::atan2(0.5 * (y0 + y1) - v[1], 0.5 * (x0 + x1) - v[0]);
          for (auto &c : corners)
            c = centre + std::remainder(c - centre, 2 * M_PI);
          std::sort(corners, corners + 4);
          for (unsigned int k = 0; k < 3; ++k)
            segments.emplace_back(corners[k], corners[k + 1]);
        }

        double total = 0;
        for (const auto &[a, b] : segments)
        {
          if (!(b > a))
            continue;
          const bool close = std::sqrt(dx * dx + dy * dy) <
                             close_fraction * std::min(x1 - x0, y1 - y0);
          const unsigned int n_theta = std::max(
              inside ? n_angular_own : (close ? n_angular_close : n_angular_min),
              static_cast<unsigned int>(std::ceil(n_full * (b - a) / (2 * M_PI))));
          const Quadrature<1> &qt = gauss(std::min(n_theta, 96u));
          for (unsigned int it = 0; it < qt.size(); ++it)
          {
            const double theta = a + (b - a) * qt.point(it)[0];
            const double ex = std::cos(theta), ey = std::sin(theta);
            double       t_lo = 0, t_hi = R;
            if (ex != 0)
            {
              const double t1 = (x0 - v[0]) / ex, t2 = (x1 - v[0]) / ex;
              t_lo = std::max(t_lo, std::min(t1, t2));
              t_hi = std::min(t_hi, std::max(t1, t2));
            }
            if (ey != 0)
            {
              const double t1 = (y0 - v[1]) / ey, t2 = (y1 - v[1]) / ey;
              t_lo = std::max(t_lo, std::min(t1, t2));
              t_hi = std::min(t_hi, std::max(t1, t2));
            }
            // Only where W matters along this ray (below exp(-n^2/2) of W_max
            // outside, n = the kernel's reach in sigmas: 8 for boltzmann).
            const auto support = kernel.ray_support(V, Vec2{{ex, ey}});
            t_lo               = std::max(t_lo, support.first / vu);
            t_hi               = std::min(t_hi, support.second / vu);
            if (!(t_hi > t_lo))
              continue;
            const unsigned int n_panels = std::max(
                1u, static_cast<unsigned int>(std::ceil((t_hi - t_lo) / width)));
            const double         panel   = (t_hi - t_lo) / n_panels;
            const Quadrature<1> &qr      = gauss(n_radial);
            const double         w_theta = (b - a) * qt.weight(it);
            for (unsigned int pnl = 0; pnl < n_panels; ++pnl)
              for (unsigned int ir = 0; ir < qr.size(); ++ir)
              {
                const double t = t_lo + panel * (pnl + qr.point(ir)[0]);
                const double W =
                    kernel.rate_density(V, Vec2{{t * vu * ex, t * vu * ey}}) *
                    kernel_scale;
                ++evaluations;
                const double weight = w_theta * panel * qr.weight(ir) * t * W;
                if (weight == 0)
                  continue;
                const Point<2> unit(
                    std::clamp((v[0] + t * ex - x0) / (x1 - x0), 0.0, 1.0),
                    std::clamp((v[1] + t * ey - y0) / (y1 - y0), 0.0, 1.0));
                basis.evaluate(unit, phi.data());
                for (unsigned int i = 0; i < dofs.size(); ++i)
                  g[row_of[dofs[i]]] += weight * phi[i];
                total += weight;
              }
          }
        }
        return total;
      }

      /// The source cell [lo, hi]'s block of K: for every point V' of the
      /// outer rule, g_r(V') (target_cell() for each cell within the reach
      /// \p R, minus r_in phi_j at V'), added with JxW' w(V') phi_j(V').
      FullMatrix<double>
      source_block(const Point<2>                             &lo,
                   const Point<2>                             &hi,
                   const double                                R,
                   const unsigned int                          n_core,
                   const std::vector<int>                     &row_of,
                   const std::vector<types::global_dof_index> &rows,
                   const std::vector<types::global_dof_index> &source,
                   std::vector<types::global_dof_index>       &target)
      {
        const auto          qx = outer_rule(lo[0], hi[0], R, width, n_core, gauss);
        const auto          qy = outer_rule(lo[1], hi[1], R, width, n_core, gauss);
        FullMatrix<double>  local(rows.size(), source.size());
        std::vector<double> g(rows.size()), phi_source(basis.size());
        for (const auto &[px, wx] : qx)
          for (const auto &[py, wy] : qy)
          {
            const Point<2> v(px, py);
            const Vec2     V{{px * vu, py * vu}};
            const double   Rv     = kernel.reach(V) / vu;
            const auto     n_full = kernel.angular_points(V);
            std::fill(g.begin(), g.end(), 0.0);
            const auto tx   = TensorGrid<2>::range(grid.axes[0], px - Rv, px + Rv);
            const auto ty   = TensorGrid<2>::range(grid.axes[1], py - Rv, py + Rv);
            double     r_in = 0;
            for (unsigned int ix = tx.first; ix <= tx.second; ++ix)
              for (unsigned int iy = ty.first; iy <= ty.second; ++iy)
                r_in += target_cell(v, V, ix, iy, Rv, n_full, row_of, g, target);
            const Point<2> unit((px - lo[0]) / (hi[0] - lo[0]),
                                (py - lo[1]) / (hi[1] - lo[1]));
            basis.evaluate(unit, phi_source.data());
            for (unsigned int j = 0; j < source.size(); ++j)
              g[row_of[source[j]]] -= r_in * phi_source[j];
            const double Jw = wx * wy * unknown_weight(v);
            for (unsigned int r = 0; r < rows.size(); ++r)
              if (g[r] != 0)
                for (unsigned int j = 0; j < source.size(); ++j)
                  local(r, j) += g[r] * Jw * phi_source[j];
          }
        return local;
      }
    };

  } // namespace

  template <int dim>
  void
  add_jump_sparsity(const DoFHandler<dim>  &dof_handler,
                    const JumpKernel<dim>  &kernel,
                    const double            velocity_unit,
                    DynamicSparsityPattern &dsp)
  {
    const TensorGrid<dim>                grid(dof_handler);
    const unsigned int                   n = dof_handler.get_fe().n_dofs_per_cell();
    std::vector<types::global_dof_index> source(n), target(n);
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      const double R      = cell_reach<dim>(kernel, cell, velocity_unit);
      const auto [lo, hi] = cell_box<dim>(cell);
      cell->get_dof_indices(source);
      grid.for_each_cell_near(lo,
                              hi,
                              R,
                              [&](const auto &i)
                              {
                                grid.at(i)->get_dof_indices(target);
                                for (const auto t : target)
                                  dsp.add_entries(t, source.begin(), source.end());
                              });
    }
  }

  template void
  add_jump_sparsity<2>(const DoFHandler<2> &,
                       const JumpKernel<2> &,
                       double,
                       DynamicSparsityPattern &);
  template void
  add_jump_sparsity<3>(const DoFHandler<3> &,
                       const JumpKernel<3> &,
                       double,
                       DynamicSparsityPattern &);

  template <>
  JumpAssemblyStatistics
  assemble_jump_kernel<2>(const DoFHandler<2>                           &dof_handler,
                          const FE_Q<2>                                 &fe,
                          const JumpKernel<2>                           &kernel,
                          const double                                   velocity_unit,
                          const double                                   time_unit,
                          const std::function<double(const Point<2> &)> &weight,
                          SparseMatrix<double>                          &K,
                          const bool                                     progress)
  {
    const TensorBasis<2> basis(fe);
    const auto           make_worker = [&](const TensorGrid<2> &grid)
    {
      return Worker{grid,
                    basis,
                    kernel,
                    velocity_unit,
                    time_unit * velocity_unit * velocity_unit,
                    kernel.width() / velocity_unit,
                    weight,
                    {},
                    std::vector<double>(basis.size()),
                    0};
    };
    return jump_assembly::assemble_by_source_cell<2>(
        dof_handler, fe, kernel, velocity_unit, K, progress, make_worker);
  }
} // namespace granbath
