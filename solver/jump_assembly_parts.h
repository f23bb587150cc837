#pragma once
// The parts of the jump-kernel assembly (solver/jump_assembly.h) that do not
// depend on how the inner integral is done: the mesh as a tensor grid, the
// basis as a tensor product, Gauss tables, and the driver that hands source
// cells to two threads and adds their blocks in source-cell order. The inner
// rules are per dimension: polar in d = 2 (jump_assembly.cc), boxes graded
// towards the source point in d = 3 (jump_assembly_3d.cc).

#include <solver/jump_assembly.h>

#include <kernels/interrupt.h>
#include <kernels/stopwatch.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/lac/full_matrix.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <unistd.h>

namespace granbath::jump_assembly
{
  using namespace dealii;

  template <int dim> using Cell = typename DoFHandler<dim>::active_cell_iterator;

  /// The mesh as a tensor grid: breakpoints per axis and the cell at an index.
  template <int dim> class TensorGrid
  {
  public:
    using Index = std::array<unsigned int, dim>;

    explicit TensorGrid(const DoFHandler<dim> &dof_handler)
    {
      for (const auto &v : dof_handler.get_triangulation().get_vertices())
        for (int d = 0; d < dim; ++d)
          axes[d].push_back(v[d]);
      for (auto &axis : axes)
      {
        std::sort(axis.begin(), axis.end());
        axis.erase(std::unique(axis.begin(),
                               axis.end(),
                               [](double a, double b) {
                                 return std::abs(a - b) <= 1e-12 * (1 + std::abs(a));
                               }),
                   axis.end());
      }
      std::size_t n = 1;
      for (const auto &axis : axes)
        n *= axis.size() - 1;
      cells.resize(n);
      for (const auto &cell : dof_handler.active_cell_iterators())
      {
        const Point<dim> c = cell->center();
        Index            i;
        for (int d = 0; d < dim; ++d)
          i[d] = index(axes[d], c[d]);
        cells[flat(i)] = cell;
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

    const Cell<dim> &
    at(const Index &i) const
    {
      return cells[flat(i)];
    }

    /// Calls \p f(index) for every cell overlapping the box [lo - R, hi + R].
    template <class F>
    void
    for_each_cell_near(const Point<dim> &lo,
                       const Point<dim> &hi,
                       const double      R,
                       F               &&f) const
    {
      std::array<std::pair<unsigned int, unsigned int>, dim> r;
      for (int d = 0; d < dim; ++d)
        r[d] = range(axes[d], lo[d] - R, hi[d] + R);
      Index i;
      for (int d = 0; d < dim; ++d)
        i[d] = r[d].first;
      while (true)
      {
        f(i);
        int d = 0;
        for (; d < dim; ++d)
        {
          if (++i[d] <= r[d].second)
            break;
          i[d] = r[d].first;
        }
        if (d == dim)
          return;
      }
    }

    std::array<std::vector<double>, dim> axes;

  private:
    static unsigned int
    index(const std::vector<double> &axis, const double v)
    {
      const auto it = std::upper_bound(axis.begin(), axis.end(), v);
      const long i  = static_cast<long>(it - axis.begin()) - 1;
      const long n  = static_cast<long>(axis.size()) - 2;
      return static_cast<unsigned int>(std::clamp(i, 0L, n));
    }

    std::size_t
    flat(const Index &i) const
    {
      std::size_t f = 0;
      for (int d = dim - 1; d >= 0; --d)
        f = f * (axes[d].size() - 1) + i[d];
      return f;
    }

    std::vector<Cell<dim>> cells;
  };

  /// phi_i at a unit point as a tensor product of 1D Lagrange polynomials
  /// on FE_Q's support points (checked against FE_Q::shape_value).
  template <int dim> class TensorBasis
  {
  public:
    explicit TensorBasis(const FE_Q<dim> &fe) : n1(fe.degree + 1)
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
      if (nodes.size() != n1 || n1 > max_points)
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
        std::array<unsigned int, dim> a;
        for (int d = 0; d < dim; ++d)
          a[d] = find(p[d]);
        factors.push_back(a);
      }
      std::vector<double> values(support.size());
      for (const double s : {0.13, 0.92})
      {
        Point<dim> test;
        for (int d = 0; d < dim; ++d)
          test[d] = d % 2 == 0 ? s : 1 - 0.77 * s;
        evaluate(test, values.data());
        for (unsigned int i = 0; i < support.size(); ++i)
          if (std::abs(values[i] - fe.shape_value(i, test)) > 1e-12)
            throw std::logic_error("jump assembly: tensor basis differs from FE_Q");
      }
    }

    unsigned int
    size() const
    {
      return factors.size();
    }

    void
    evaluate(const Point<dim> &unit, double *out) const
    {
      double l[dim][max_points];
      for (int d = 0; d < dim; ++d)
        lagrange(unit[d], l[d]);
      for (unsigned int i = 0; i < factors.size(); ++i)
      {
        double v = l[0][factors[i][0]];
        for (int d = 1; d < dim; ++d)
          v *= l[d][factors[i][d]];
        out[i] = v;
      }
    }

    /// Points per axis (degree + 1).
    unsigned int
    n_1d() const
    {
      return n1;
    }

    /// phi_i's factor along axis d: the 1D polynomial of index factor(i)[d].
    const std::array<unsigned int, dim> &
    factor(const unsigned int i) const
    {
      return factors[i];
    }

    /// The 1D Lagrange polynomials at t.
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

  private:
    static constexpr unsigned int max_points = 16;

    unsigned int                               n1;
    std::vector<double>                        nodes;
    std::vector<std::array<unsigned int, dim>> factors;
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
  inline std::vector<std::pair<double, double>>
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
      const double points = std::min(std::ceil(n_per_width * scale * (hi - lo) / width),
                                     std::ceil(n_max_outer * scale));
      add(lo, hi, points > n_core ? static_cast<unsigned int>(points) : n_core);
    }
    return rule;
  }

  /// Largest reach (scaled) over a cell: the reach is convex in V, so at a corner.
  template <int dim>
  double
  cell_reach(const JumpKernel<dim> &kernel, const Cell<dim> &cell, const double vu)
  {
    double R = 0;
    for (const unsigned int k : cell->vertex_indices())
    {
      const Point<dim> p = cell->vertex(k);
      Vec<dim>         V;
      for (int d = 0; d < dim; ++d)
        V[d] = p[d] * vu;
      R = std::max(R, kernel.reach(V) / vu);
    }
    return R;
  }

  /// The cell's lowest and highest corner (axis-aligned boxes).
  template <int dim>
  std::pair<Point<dim>, Point<dim>>
  cell_box(const Cell<dim> &cell)
  {
    return {cell->vertex(0), cell->vertex(GeometryInfo<dim>::vertices_per_cell - 1)};
  }

  /// The rows of a source cell's block: the dofs of every cell within the
  /// reach \p R of the cell [lo, hi], numbered through \p row_of.
  template <int dim>
  void
  collect_rows(const TensorGrid<dim>                &grid,
               const Point<dim>                     &lo,
               const Point<dim>                     &hi,
               const double                          R,
               std::vector<int>                     &row_of,
               std::vector<types::global_dof_index> &rows,
               std::vector<types::global_dof_index> &target)
  {
    rows.clear();
    grid.for_each_cell_near(lo,
                            hi,
                            R,
                            [&](const auto &i)
                            {
                              grid.at(i)->get_dof_indices(target);
                              for (const auto t : target)
                                if (row_of[t] < 0)
                                {
                                  row_of[t] = rows.size();
                                  rows.push_back(t);
                                }
                            });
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

  /// The assembly's loop: two threads take source cells in turn; for each,
  /// the rows within its reach and the block \p make_worker()'s
  /// source_block(lo, hi, R, n_core, row_of, rows, source) computes, added
  /// in source-cell order. A SIGINT/SIGTERM stops every thread at its next
  /// source cell (an 85 s assembly at M = 1e3 answers Ctrl-C within a
  /// cell's time).
  template <int dim, class MakeWorker>
  JumpAssemblyStatistics
  assemble_by_source_cell(const DoFHandler<dim> &dof_handler,
                          const FE_Q<dim>       &fe,
                          const JumpKernel<dim> &kernel,
                          const double           velocity_unit,
                          SparseMatrix<double>  &K,
                          const bool             progress,
                          const MakeWorker      &make_worker)
  {
    const Stopwatch        stopwatch;
    const TensorGrid<dim>  grid(dof_handler);
    std::vector<Cell<dim>> cells;
    for (const auto &cell : dof_handler.active_cell_iterators())
      cells.push_back(cell);

    std::atomic<std::size_t>   next{0};
    std::atomic<unsigned long> evaluations{0};
    OrderedAdder               adder(K);
    ProgressLine               progress_line(progress, stopwatch);
    const auto                 work = [&](const bool reporter)
    {
      auto                                 w = make_worker(grid);
      std::vector<int>                     row_of(dof_handler.n_dofs(), -1);
      const unsigned int                   n = fe.n_dofs_per_cell();
      std::vector<types::global_dof_index> rows, source(n), target(n);
      for (std::size_t c = next++; c < cells.size(); c = next++)
      {
        if (interrupt_requested())
        {
          adder.stop();
          break;
        }
        const Cell<dim> &cell = cells[c];
        const double     R    = cell_reach<dim>(kernel, cell, velocity_unit);
        const auto [lo, hi]   = cell_box<dim>(cell);
        cell->get_dof_indices(source);
        collect_rows<dim>(grid, lo, hi, R, row_of, rows, target);
        const FullMatrix<double> local =
            w.source_block(lo, hi, R, fe.degree + 2, row_of, rows, source, target);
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
} // namespace granbath::jump_assembly
