#include "jump_assembly.h"

#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/full_matrix.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <unistd.h>
#include <vector>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    using Cell = DoFHandler<2>::active_cell_iterator;

    /// The mesh as a tensor grid: breakpoints per axis and the cell at (ix, iy).
    class TensorGrid
    {
    public:
      explicit TensorGrid(const DoFHandler<2> &dof_handler)
      {
        for (const auto &v : dof_handler.get_triangulation().get_vertices())
        {
          x.push_back(v[0]);
          y.push_back(v[1]);
        }
        for (auto *axis : {&x, &y})
        {
          std::sort(axis->begin(), axis->end());
          axis->erase(std::unique(axis->begin(),
                                  axis->end(),
                                  [](double a, double b) {
                                    return std::abs(a - b) <= 1e-12 * (1 + std::abs(a));
                                  }),
                      axis->end());
        }
        cells.resize((x.size() - 1) * (y.size() - 1));
        for (const auto &cell : dof_handler.active_cell_iterators())
        {
          const Point<2> c  = cell->center();
          const auto     ix = index(x, c[0]), iy = index(y, c[1]);
          cells[ix + (x.size() - 1) * iy] = cell;
        }
        if (dof_handler.get_triangulation().n_active_cells() != cells.size())
          throw std::logic_error("jump assembly: the mesh is not a tensor grid");
      }

      /// Cell indices [first, last] along \p axis overlapping [lo, hi].
      static std::pair<unsigned int, unsigned int>
      range(const std::vector<double> &axis, const double lo, const double hi)
      {
        return {index(axis, lo), index(axis, hi)};
      }

      const Cell &
      at(const unsigned int ix, const unsigned int iy) const
      {
        return cells[ix + (x.size() - 1) * iy];
      }

      std::vector<double> x, y;

    private:
      static unsigned int
      index(const std::vector<double> &axis, const double v)
      {
        const auto it = std::upper_bound(axis.begin(), axis.end(), v);
        const long i  = static_cast<long>(it - axis.begin()) - 1;
        const long n  = static_cast<long>(axis.size()) - 2;
        return static_cast<unsigned int>(std::clamp(i, 0L, n));
      }

      std::vector<Cell> cells;
    };

    /// phi_i at a unit point as a tensor product of 1D Lagrange polynomials
    /// on FE_Q's support points (checked against FE_Q::shape_value).
    class TensorBasis
    {
    public:
      explicit TensorBasis(const FE_Q<2> &fe) : n1(fe.degree + 1)
      {
        const auto &support = fe.get_unit_support_points();
        for (const auto &p : support)
          nodes.push_back(p[0]);
        std::sort(nodes.begin(), nodes.end());
        nodes.erase(std::unique(nodes.begin(),
                                nodes.end(),
                                [](double a, double b)
                                { return std::abs(a - b) < 1e-12; }),
                    nodes.end());
        if (nodes.size() != n1)
          throw std::logic_error("jump assembly: unexpected FE_Q support points");
        const auto find = [this](const double v)
        {
          unsigned int best = 0;
          for (unsigned int a = 1; a < n1; ++a)
            if (std::abs(nodes[a] - v) < std::abs(nodes[best] - v))
              best = a;
          return best;
        };
        for (const auto &p : support)
        {
          ax.push_back(find(p[0]));
          ay.push_back(find(p[1]));
        }
        std::vector<double> values(support.size());
        for (const Point<2> test : {Point<2>(0.13, 0.71), Point<2>(0.92, 0.05)})
        {
          evaluate(test, values.data());
          for (unsigned int i = 0; i < support.size(); ++i)
            if (std::abs(values[i] - fe.shape_value(i, test)) > 1e-12)
              throw std::logic_error("jump assembly: tensor basis differs from FE_Q");
        }
      }

      unsigned int
      size() const
      {
        return ax.size();
      }

      void
      evaluate(const Point<2> &unit, double *out) const
      {
        double lx[16], ly[16];
        lagrange(unit[0], lx);
        lagrange(unit[1], ly);
        for (unsigned int i = 0; i < ax.size(); ++i)
          out[i] = lx[ax[i]] * ly[ay[i]];
      }

    private:
      void
      lagrange(const double t, double *out) const
      {
        for (unsigned int a = 0; a < n1; ++a)
        {
          double l = 1;
          for (unsigned int b = 0; b < n1; ++b)
            if (b != a)
              l *= (t - nodes[b]) / (nodes[a] - nodes[b]);
          out[a] = l;
        }
      }

      unsigned int              n1;
      std::vector<double>       nodes;
      std::vector<unsigned int> ax, ay;
    };

    /// Gauss-Legendre rules on [0, 1], by point count.
    class GaussTables
    {
    public:
      const Quadrature<1> &
      operator()(const unsigned int n)
      {
        if (rules.size() <= n)
          rules.resize(n + 1);
        if (rules[n].size() == 0)
          rules[n] = QGauss<1>(n);
        return rules[n];
      }

    private:
      std::vector<Quadrature<1>> rules;
    };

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
    /// Outer points across an edge strip at Q3. The outer rule's points
    /// (strips and per width) scale with degree + 2 (Q3: 5), so that the
    /// error estimate's solve one degree higher refines the outer rule too
    /// and sees its error (docs/effect_boltzmann.md, "The outer rule").
    constexpr unsigned int n_strip = 12;
    /// Outer points per kernel width k sigma at Q3 where the reach spans half
    /// the cell or more (an edge strip's 12 points over its reach of about
    /// 7 k sigma), at most n_max_outer.
    constexpr double       n_per_width = 1.7;
    constexpr unsigned int n_max_outer = 40;

    /// Outer rule in one axis of a source cell: Gauss in the core and, when
    /// the reach is below half the cell, separate rules across the two edge
    /// strips, where g varies on the kernel's scale (the jumps that cross
    /// into the neighbour cell see its polynomial). When the reach covers
    /// half the cell or more but the kernel's width is still below the
    /// cell, g varies on that width everywhere in the cell: one Gauss rule
    /// with n_per_width points per kernel width across it (the strips'
    /// density), at least n_core (docs/effect_boltzmann.md, "The outer
    /// rule").
    std::vector<std::pair<double, double>>
    outer_rule(const double       lo,
               const double       hi,
               const double       R,
               const double       width,
               const unsigned int n_core,
               GaussTables       &gauss)
    {
      std::vector<std::pair<double, double>> rule; // (point, weight)
      const auto add = [&](const double a, const double b, const unsigned int n)
      {
        const Quadrature<1> &q = gauss(n);
        for (unsigned int i = 0; i < q.size(); ++i)
          rule.emplace_back(a + (b - a) * q.point(i)[0], (b - a) * q.weight(i));
      };
      const double scale = n_core / 5.0; // degree + 2 over Q3's
      if (2 * R < hi - lo)
      {
        const auto n = static_cast<unsigned int>(std::ceil(n_strip * scale));
        add(lo, lo + R, n);
        add(lo + R, hi - R, n_core);
        add(hi - R, hi, n);
      }
      else
      {
        const double points =
            std::min(std::ceil(n_per_width * scale * (hi - lo) / width),
                     std::ceil(n_max_outer * scale));
        add(lo, hi, points > n_core ? static_cast<unsigned int>(points) : n_core);
      }
      return rule;
    }

    /// Everything one thread needs.
    struct Worker
    {
      const TensorGrid    &grid;
      const TensorBasis   &basis;
      const JumpKernel<2> &kernel;
      double               vu, kernel_scale; ///< velocity unit; tau vu^2
      GaussTables          gauss;
      std::vector<double>  phi;
      unsigned long        evaluations = 0;

      /// Add to g (indexed through row_of) the integral over the target cell
      /// (ix, iy) within radius R of v of W' phi_i, and return the integral
      /// of W' there.
      double
      target_cell(const Point<2>                       &v,
                  const Vec2                           &V,
                  const unsigned int                    ix,
                  const unsigned int                    iy,
                  const double                          R,
                  const double                          width,
                  const unsigned int                    n_full,
                  const std::vector<int>               &row_of,
                  std::vector<double>                  &g,
                  std::vector<types::global_dof_index> &dofs)
      {
        const double x0 = grid.x[ix], x1 = grid.x[ix + 1], y0 = grid.y[iy],
                     y1 = grid.y[iy + 1];
        // Nearest point of the cell: beyond the reach nothing to do.
        const double dx = std::max({x0 - v[0], 0.0, v[0] - x1});
        const double dy = std::max({y0 - v[1], 0.0, v[1] - y1});
        if (dx * dx + dy * dy >= R * R)
          return 0.0;
        const Cell &cell = grid.at(ix, iy);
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
      source_block(const Point<2>                                &lo,
                   const Point<2>                                &hi,
                   const double                                   R,
                   const double                                   width,
                   const unsigned int                             n_core,
                   const std::function<double(const Point<2> &)> &weight,
                   const std::vector<int>                        &row_of,
                   const std::vector<types::global_dof_index>    &rows,
                   const std::vector<types::global_dof_index>    &source,
                   std::vector<types::global_dof_index>          &target)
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
            const auto tx   = TensorGrid::range(grid.x, px - Rv, px + Rv);
            const auto ty   = TensorGrid::range(grid.y, py - Rv, py + Rv);
            double     r_in = 0;
            for (unsigned int ix = tx.first; ix <= tx.second; ++ix)
              for (unsigned int iy = ty.first; iy <= ty.second; ++iy)
                r_in += target_cell(v, V, ix, iy, Rv, width, n_full, row_of, g, target);
            const Point<2> unit((px - lo[0]) / (hi[0] - lo[0]),
                                (py - lo[1]) / (hi[1] - lo[1]));
            basis.evaluate(unit, phi_source.data());
            for (unsigned int j = 0; j < source.size(); ++j)
              g[row_of[source[j]]] -= r_in * phi_source[j];
            const double Jw = wx * wy * weight(v);
            for (unsigned int r = 0; r < rows.size(); ++r)
              if (g[r] != 0)
                for (unsigned int j = 0; j < source.size(); ++j)
                  local(r, j) += g[r] * Jw * phi_source[j];
          }
        return local;
      }
    };

    /// Largest reach (scaled) over a cell: the reach is convex in V, so at a corner.
    double
    cell_reach(const JumpKernel<2> &kernel, const Cell &cell, const double vu)
    {
      double R = 0;
      for (unsigned int k = 0; k < 4; ++k)
      {
        const Point<2> p = cell->vertex(k);
        R                = std::max(R, kernel.reach(Vec2{{p[0] * vu, p[1] * vu}}) / vu);
      }
      return R;
    }

    /// The rows of a source cell's block: the dofs of every cell within the
    /// reach \p R of the cell [lo, hi], numbered through \p row_of.
    void
    collect_rows(const TensorGrid                     &grid,
                 const Point<2>                       &lo,
                 const Point<2>                       &hi,
                 const double                          R,
                 std::vector<int>                     &row_of,
                 std::vector<types::global_dof_index> &rows,
                 std::vector<types::global_dof_index> &target)
    {
      rows.clear();
      const auto rx = TensorGrid::range(grid.x, lo[0] - R, hi[0] + R);
      const auto ry = TensorGrid::range(grid.y, lo[1] - R, hi[1] + R);
      for (unsigned int ix = rx.first; ix <= rx.second; ++ix)
        for (unsigned int iy = ry.first; iy <= ry.second; ++iy)
        {
          grid.at(ix, iy)->get_dof_indices(target);
          for (const auto i : target)
            if (row_of[i] < 0)
            {
              row_of[i] = rows.size();
              rows.push_back(i);
            }
        }
    }

    /// The source cells' blocks added to K in source-cell order, whichever
    /// thread finished first: an entry's sum of contributions is then the
    /// same in every run (bitwise equal resumed runs, docs/stability.md).
    class OrderedAdder
    {
    public:
      explicit OrderedAdder(SparseMatrix<double> &matrix) : K(matrix)
      {
      }

      /// Waits for source cell \p c's turn; false if stopped meanwhile.
      bool
      add(const std::size_t                           c,
          const std::vector<types::global_dof_index> &rows,
          const std::vector<types::global_dof_index> &source,
          const FullMatrix<double>                   &local)
      {
        {
          std::unique_lock<std::mutex> lock(add_mutex);
          added.wait(lock, [&] { return next_to_add == c || stopped; });
          if (stopped)
            return false;
          K.add(rows, source, local);
          ++next_to_add;
        }
        added.notify_all();
        return true;
      }

      /// The threads waiting to add their cells in order stop too.
      void
      stop()
      {
        {
          const std::lock_guard<std::mutex> lock(add_mutex);
          stopped = true;
        }
        added.notify_all();
      }

      bool
      was_stopped() const
      {
        return stopped;
      }

    private:
      SparseMatrix<double>   &K;
      std::mutex              add_mutex;
      std::condition_variable added;
      std::size_t             next_to_add = 0; ///< guarded by add_mutex
      std::atomic<bool>       stopped{false};
    };

    /// The progress line on stderr: every second on a terminal, every 5 s
    /// otherwise. Called by the main thread only, between its source cells.
    class ProgressLine
    {
    public:
      ProgressLine(const bool progress, const Stopwatch &stopwatch)
          : enabled(progress), tty(isatty(STDERR_FILENO)), interval(tty ? 1.0 : 5.0),
            watch(stopwatch)
      {
      }

      void
      report(const std::size_t started, const std::size_t n_cells)
      {
        const double elapsed = watch.seconds();
        if (!enabled || elapsed - reported < interval)
          return;
        reported          = elapsed;
        const double done = std::min<double>(started, n_cells) / n_cells;
        std::cerr << (tty ? "\r" : "") << "granbath: jump-kernel assembly "
                  << static_cast<int>(100 * done) << "% of " << n_cells
                  << " source cells, " << static_cast<int>(elapsed) << " s elapsed, ~"
                  << static_cast<int>(done > 0 ? elapsed * (1 - done) / done : 0)
                  << " s left" << (tty ? "   " : "\n") << std::flush;
        printed = true;
      }

      void
      finish() const
      {
        if (printed && tty)
          std::cerr << '\n';
      }

    private:
      const bool       enabled, tty;
      const double     interval;
      const Stopwatch &watch;
      double           reported = 0;
      bool             printed  = false;
    };
  } // namespace

  template <>
  void
  add_jump_sparsity<2>(const DoFHandler<2>    &dof_handler,
                       const JumpKernel<2>    &kernel,
                       const double            velocity_unit,
                       DynamicSparsityPattern &dsp)
  {
    const TensorGrid                     grid(dof_handler);
    const unsigned int                   n = dof_handler.get_fe().n_dofs_per_cell();
    std::vector<types::global_dof_index> source(n), target(n);
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      const double   R  = cell_reach(kernel, cell, velocity_unit);
      const Point<2> lo = cell->vertex(0), hi = cell->vertex(3);
      const auto     rx = TensorGrid::range(grid.x, lo[0] - R, hi[0] + R);
      const auto     ry = TensorGrid::range(grid.y, lo[1] - R, hi[1] + R);
      cell->get_dof_indices(source);
      for (unsigned int ix = rx.first; ix <= rx.second; ++ix)
        for (unsigned int iy = ry.first; iy <= ry.second; ++iy)
        {
          grid.at(ix, iy)->get_dof_indices(target);
          for (const auto i : target)
            dsp.add_entries(i, source.begin(), source.end());
        }
    }
  }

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
    const Stopwatch   stopwatch;
    const TensorGrid  grid(dof_handler);
    const TensorBasis basis(fe);
    std::vector<Cell> cells;
    for (const auto &cell : dof_handler.active_cell_iterators())
      cells.push_back(cell);

    std::atomic<std::size_t>   next{0};
    std::atomic<unsigned long> evaluations{0};
    OrderedAdder               adder(K);
    ProgressLine               progress_line(progress, stopwatch);
    const auto                 work = [&](const bool reporter)
    {
      Worker                               w{grid,
               basis,
               kernel,
               velocity_unit,
               time_unit * velocity_unit * velocity_unit,
               {},
               std::vector<double>(basis.size()),
               0};
      std::vector<int>                     row_of(dof_handler.n_dofs(), -1);
      std::vector<types::global_dof_index> rows, source(basis.size()),
          target(basis.size());
      const double width = kernel.width() / velocity_unit;
      for (std::size_t c = next++; c < cells.size(); c = next++)
      {
        // A SIGINT/SIGTERM stops every thread at its next source cell (an
        // 85 s assembly at M = 1e3 answers Ctrl-C within a cell's time).
        if (interrupt_requested())
        {
          adder.stop();
          break;
        }
        const Cell    &cell = cells[c];
        const double   R    = cell_reach(kernel, cell, velocity_unit);
        const Point<2> lo = cell->vertex(0), hi = cell->vertex(3);
        cell->get_dof_indices(source);
        collect_rows(grid, lo, hi, R, row_of, rows, target);
        const FullMatrix<double> local = w.source_block(
            lo, hi, R, width, fe.degree + 2, weight, row_of, rows, source, target);
        if (!adder.add(c, rows, source, local))
          break;
        for (const auto i : rows)
          row_of[i] = -1;
        if (reporter)
          progress_line.report(next.load(), cells.size());
      }
      evaluations += w.evaluations;
    };
    std::vector<std::thread> threads;
    const unsigned int       n_threads =
        std::max(1u, std::min(2u, std::thread::hardware_concurrency()));
    for (unsigned int t = 1; t < n_threads; ++t)
      threads.emplace_back(work, false);
    work(true);
    for (auto &t : threads)
      t.join();
    progress_line.finish();
    if (adder.was_stopped())
      throw Interrupted("the jump-kernel assembly");
    return {stopwatch.seconds(), evaluations.load()};
  }

  template <>
  void
  add_jump_sparsity<3>(const DoFHandler<3> &,
                       const JumpKernel<3> &,
                       double,
                       DynamicSparsityPattern &)
  {
    throw std::logic_error("no jump kernel is assembled in d = 3");
  }

  template <>
  JumpAssemblyStatistics
  assemble_jump_kernel<3>(const DoFHandler<3> &,
                          const FE_Q<3> &,
                          const JumpKernel<3> &,
                          double,
                          double,
                          const std::function<double(const Point<3> &)> &,
                          SparseMatrix<double> &,
                          bool)
  {
    throw std::logic_error("no jump kernel is assembled in d = 3");
  }
} // namespace granbath
