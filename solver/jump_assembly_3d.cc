// The jump-kernel assembly in d = 3 (solver/jump_assembly.h): the inner
// integral g_i(V') = int W(V' -> V) phi_i(V) dV over each target cell by
// boxes graded towards the source point V' (docs/effect_boltzmann.md,
// "Three dimensions").
//
// W = A(e, q)/q, A smooth in the jump length q and its direction e, so the
// integrand has an integrable 1/q singularity at V = V' whose value depends
// on the direction: no tensor rule in V converges there. The rule:
//  - the cell holding V' is split at V' into boxes with V' at a corner; a
//    box with V' at its corner is the union of the 3 pyramids with apex V'
//    over its far faces, and in pyramid coordinates V = V' + t (F(a, b) - V')
//    (F on the face, t in [0, 1], dV = t^2 h da db dt, h the apex's height)
//    the integrand is t h A phi / |F - V'|: smooth, the direction a smooth
//    function of the face point. Boxes longer than twice their shortest
//    side are first halved (a thin pyramid is nearly singular in (a, b));
//  - every other box is taken by a tensor Gauss rule once its distance from
//    V' is at least eta times its largest side (the error of Gauss for 1/q
//    then falls like (3 + sqrt 8)^(-2n) at eta = 1), and halved along its
//    longest side until it is;
//  - Gauss points per axis grow with the box's side over the kernel's width
//    k sigma, on which A varies; boxes outside the kernel's support ball
//    (JumpKernel::support_ball) are skipped.
// The outer integral over V' and the weak form are those of d = 2.
#include "jump_assembly_parts.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace granbath
{
  using namespace dealii;
  using jump_assembly::GaussTables;
  using jump_assembly::outer_rule;
  using jump_assembly::TensorBasis;
  using jump_assembly::TensorGrid;

  namespace
  {
    /// An axis-aligned box [lo, hi] (scaled velocities).
    struct Box
    {
      Point<3> lo, hi;

      double
      side(const unsigned int a) const
      {
        return hi[a] - lo[a];
      }

      unsigned int
      longest() const
      {
        unsigned int a = 0;
        for (unsigned int b = 1; b < 3; ++b)
          if (side(b) > side(a))
            a = b;
        return a;
      }

      double
      distance(const Point<3> &p) const
      {
        double d2 = 0;
        for (unsigned int a = 0; a < 3; ++a)
        {
          const double d = std::max({lo[a] - p[a], 0.0, p[a] - hi[a]});
          d2 += d * d;
        }
        return std::sqrt(d2);
      }

      std::pair<Box, Box>
      halves(const unsigned int a, const double at) const
      {
        Box first = *this, second = *this;
        first.hi[a]  = at;
        second.lo[a] = at;
        return {first, second};
      }
    };

    /// Sides shorter than this share of the cell are dropped (V' on a face).
    constexpr double degenerate = 1e-12;
    constexpr double max_aspect = 2.0;
    constexpr int    max_depth  = 40;

    /// Everything one thread needs (the rule's constants: InnerRule3D).
    struct Worker3
    {
      const TensorGrid<3>                           &grid;
      const TensorBasis<3>                          &basis;
      const JumpKernel<3>                           &kernel;
      double                                         vu, kernel_scale; ///< tau vu^3
      double                                         width;            ///< scaled
      const std::function<double(const Point<3> &)> &unknown_weight;   ///< w
      InnerRule3D                                    rule;
      GaussTables                                    gauss;
      std::vector<double>                            phi;
      unsigned long                                  evaluations = 0;

      // Scratch: the target cell's share of g, and gauss_box's tables.
      std::vector<double>                cell_g;
      std::array<std::vector<double>, 3> lagrange, coordinate;
      std::vector<double>                sum_z, sum_y;

      // The source point and the target cell being integrated.
      Point<3>                v;
      Vec<3>                  V;
      Point<3>                ball_centre;
      double                  ball_radius = 0;
      Box                     cell;
      const std::vector<int> *row_of = nullptr;
      std::vector<double>    *g      = nullptr;

      /// Points per axis for a side of length \p side.
      unsigned int
      points(const double side, const unsigned int n_min) const
      {
        const double n = std::ceil(rule.points_per_width * side / width);
        return static_cast<unsigned int>(std::clamp(n, double(n_min), 64.0));
      }

      /// W at the scaled point x (physical units times the scale).
      double
      rate_at(const Point<3> &x)
      {
        Vec<3> e;
        double q2 = 0;
        for (unsigned int a = 0; a < 3; ++a)
        {
          e[a] = (x[a] - v[a]) * vu;
          q2 += e[a] * e[a];
        }
        // No jump of the rule is near underflow: its points keep a share of
        // the cell's side from V'.
        const double q = std::sqrt(q2);
        for (unsigned int a = 0; a < 3; ++a)
          e[a] /= q;
        ++evaluations;
        return kernel.rate_density_along(V, q, e) * kernel_scale;
      }

      /// W phi_i at the scaled point x times \p weight, added to cell_g.
      double
      add_point(const Point<3> &x, const double weight)
      {
        const double w = weight * rate_at(x);
        if (w == 0)
          return 0;
        Point<3> unit;
        for (unsigned int a = 0; a < 3; ++a)
          unit[a] = std::clamp((x[a] - cell.lo[a]) / cell.side(a), 0.0, 1.0);
        basis.evaluate(unit, phi.data());
        for (unsigned int i = 0; i < phi.size(); ++i)
          cell_g[i] += w * phi[i];
        return w;
      }

      /// A tensor Gauss rule on the box, summed by factors: the 1D
      /// polynomials at each axis's points, contracted one axis at a time.
      double
      gauss_box(const Box &b)
      {
        const unsigned int   np = basis.n_1d();
        const Quadrature<1> *q[3];
        unsigned int         n[3];
        for (unsigned int a = 0; a < 3; ++a)
        {
          q[a] = &gauss(points(b.side(a), rule.box_points));
          n[a] = q[a]->size();
          lagrange[a].resize(n[a] * np);
          coordinate[a].resize(n[a]);
          for (unsigned int i = 0; i < n[a]; ++i)
          {
            coordinate[a][i] = b.lo[a] + b.side(a) * q[a]->point(i)[0];
            basis.lagrange(
                std::clamp((coordinate[a][i] - cell.lo[a]) / cell.side(a), 0.0, 1.0),
                &lagrange[a][i * np]);
          }
        }
        const double volume = b.side(0) * b.side(1) * b.side(2);
        double       total  = 0;
        // sum_z[i][j][c] = sum_k w_ijk L_z[k][c], then over y, then over x.
        sum_z.assign(n[0] * n[1] * np, 0.0);
        for (unsigned int i = 0; i < n[0]; ++i)
          for (unsigned int j = 0; j < n[1]; ++j)
            for (unsigned int k = 0; k < n[2]; ++k)
            {
              const Point<3> x(coordinate[0][i], coordinate[1][j], coordinate[2][k]);
              const double   w = volume * q[0]->weight(i) * q[1]->weight(j) *
                               q[2]->weight(k) * rate_at(x);
              total += w;
              for (unsigned int c = 0; c < np; ++c)
                sum_z[(i * n[1] + j) * np + c] += w * lagrange[2][k * np + c];
            }
        sum_y.assign(n[0] * np * np, 0.0);
        for (unsigned int i = 0; i < n[0]; ++i)
          for (unsigned int j = 0; j < n[1]; ++j)
            for (unsigned int bb = 0; bb < np; ++bb)
              for (unsigned int c = 0; c < np; ++c)
                sum_y[(i * np + bb) * np + c] +=
                    sum_z[(i * n[1] + j) * np + c] * lagrange[1][j * np + bb];
        for (unsigned int r = 0; r < phi.size(); ++r)
        {
          const auto &f   = basis.factor(r);
          double      sum = 0;
          for (unsigned int i = 0; i < n[0]; ++i)
            sum += lagrange[0][i * np + f[0]] * sum_y[(i * np + f[1]) * np + f[2]];
          cell_g[r] += sum;
        }
        return total;
      }

      /// The pyramid with apex v over the face of \p b at b's far side in
      /// axis a (v is a corner of b).
      double
      pyramid(const Box &b, const unsigned int a)
      {
        const unsigned int a1 = (a + 1) % 3, a2 = (a + 2) % 3;
        const double       far =
            std::abs(b.lo[a] - v[a]) > std::abs(b.hi[a] - v[a]) ? b.lo[a] : b.hi[a];
        const double         h     = std::abs(far - v[a]);
        const Quadrature<1> &q1    = gauss(points(b.side(a1), rule.face_points));
        const Quadrature<1> &q2    = gauss(points(b.side(a2), rule.face_points));
        const Quadrature<1> &qt    = gauss(rule.radial_points);
        double               total = 0;
        for (unsigned int i = 0; i < q1.size(); ++i)
          for (unsigned int j = 0; j < q2.size(); ++j)
          {
            Point<3> F;
            F[a]                = far;
            F[a1]               = b.lo[a1] + b.side(a1) * q1.point(i)[0];
            F[a2]               = b.lo[a2] + b.side(a2) * q2.point(j)[0];
            const double L      = F.distance(v);
            const double w_face = b.side(a1) * q1.weight(i) * b.side(a2) * q2.weight(j);
            const auto   n_panels = static_cast<unsigned int>(std::ceil(L / width));
            const double panel    = 1.0 / std::max(1u, n_panels);
            for (unsigned int p = 0; p < std::max(1u, n_panels); ++p)
              for (unsigned int k = 0; k < qt.size(); ++k)
              {
                const double t = panel * (p + qt.point(k)[0]);
                total += add_point(v + t * (F - v),
                                   w_face * panel * qt.weight(k) * t * t * h);
              }
          }
        return total;
      }

      /// A box with v at one of its corners.
      double
      corner_box(const Box &b, const int depth)
      {
        const unsigned int a        = b.longest();
        double             shortest = b.side(0);
        for (unsigned int c = 1; c < 3; ++c)
          shortest = std::min(shortest, b.side(c));
        if (b.side(a) > max_aspect * shortest && depth < max_depth)
        {
          // Halve the long side: the half at v keeps v at a corner.
          const auto [first, second] = b.halves(a, 0.5 * (b.lo[a] + b.hi[a]));
          const bool v_in_first      = std::abs(first.lo[a] - v[a]) < 0.25 * b.side(a);
          return corner_box(v_in_first ? first : second, depth + 1) +
                 box(v_in_first ? second : first, depth + 1);
        }
        double total = 0;
        for (unsigned int c = 0; c < 3; ++c)
          total += pyramid(b, c);
        return total;
      }

      /// Any part of the target cell.
      double
      box(const Box &b, const int depth)
      {
        if (b.distance(ball_centre) > ball_radius)
          return 0;
        const double distance = b.distance(v);
        if (distance == 0)
          return split_at_source(b, depth);
        const unsigned int a = b.longest();
        if (distance >= rule.eta * b.side(a) || depth >= max_depth)
          return gauss_box(b);
        const auto [first, second] = b.halves(a, 0.5 * (b.lo[a] + b.hi[a]));
        return box(first, depth + 1) + box(second, depth + 1);
      }

      /// The box holding v, cut at v into boxes with v at a corner.
      double
      split_at_source(const Box &b, const int depth)
      {
        double total = 0;
        for (unsigned int octant = 0; octant < 8; ++octant)
        {
          Box  part  = b;
          bool empty = false;
          for (unsigned int a = 0; a < 3; ++a)
          {
            if (octant & (1u << a))
              part.lo[a] = v[a];
            else
              part.hi[a] = v[a];
            empty = empty || part.side(a) <= degenerate * cell.side(a);
          }
          if (!empty)
            total += corner_box(part, depth + 1);
        }
        return total;
      }

      /// Add to g the integral over the target cell \p target of W phi_i,
      /// and return the integral of W there.
      double
      target_cell(const Box                                  &target,
                  const std::vector<types::global_dof_index> &target_dofs)
      {
        cell = target;
        std::fill(cell_g.begin(), cell_g.end(), 0.0);
        const double total = box(target, 0);
        for (unsigned int i = 0; i < target_dofs.size(); ++i)
          (*g)[(*row_of)[target_dofs[i]]] += cell_g[i];
        return total;
      }

      /// Set the source point: its physical velocity and the support ball.
      void
      set_source(const Point<3> &x)
      {
        v = x;
        for (unsigned int a = 0; a < 3; ++a)
          V[a] = x[a] * vu;
        const auto [centre, radius] = kernel.support_ball(V);
        for (unsigned int a = 0; a < 3; ++a)
          ball_centre[a] = x[a] + centre[a] / vu;
        ball_radius = radius / vu;
      }

      /// The integral over every cell the support ball reaches, added to g
      /// (numbered through numbering); returns r_in.
      double
      all_targets(const std::vector<int>               &numbering,
                  std::vector<double>                  &gain,
                  std::vector<types::global_dof_index> &target_dofs)
      {
        row_of      = &numbering;
        g           = &gain;
        double r_in = 0;
        grid.for_each_cell_near(ball_centre,
                                ball_centre,
                                ball_radius,
                                [&](const auto &i)
                                {
                                  const auto &c = grid.at(i);
                                  const Box   target{c->vertex(0), c->vertex(7)};
                                  if (target.distance(ball_centre) > ball_radius)
                                    return;
                                  c->get_dof_indices(target_dofs);
                                  r_in += target_cell(target, target_dofs);
                                });
        return r_in;
      }

      /// The source cell [lo, hi]'s block of K, as in d = 2.
      FullMatrix<double>
      source_block(const Point<3>                             &lo,
                   const Point<3>                             &hi,
                   const double                                R,
                   const unsigned int                          n_core,
                   const std::vector<int>                     &numbering,
                   const std::vector<types::global_dof_index> &rows,
                   const std::vector<types::global_dof_index> &source,
                   std::vector<types::global_dof_index>       &target_dofs)
      {
        std::array<std::vector<std::pair<double, double>>, 3> q;
        for (unsigned int a = 0; a < 3; ++a)
          q[a] = outer_rule(lo[a], hi[a], R, width, n_core, gauss);
        FullMatrix<double>  local(rows.size(), source.size());
        std::vector<double> gain(rows.size()), phi_source(basis.size());
        for (const auto &[px, wx] : q[0])
          for (const auto &[py, wy] : q[1])
            for (const auto &[pz, wz] : q[2])
            {
              const Point<3> x(px, py, pz);
              set_source(x);
              std::fill(gain.begin(), gain.end(), 0.0);
              const double   r_in = all_targets(numbering, gain, target_dofs);
              const Point<3> unit((px - lo[0]) / (hi[0] - lo[0]),
                                  (py - lo[1]) / (hi[1] - lo[1]),
                                  (pz - lo[2]) / (hi[2] - lo[2]));
              basis.evaluate(unit, phi_source.data());
              for (unsigned int j = 0; j < source.size(); ++j)
                gain[numbering[source[j]]] -= r_in * phi_source[j];
              const double Jw = wx * wy * wz * unknown_weight(x);
              for (unsigned int r = 0; r < rows.size(); ++r)
                if (gain[r] != 0)
                  for (unsigned int j = 0; j < source.size(); ++j)
                    local(r, j) += gain[r] * Jw * phi_source[j];
            }
        return local;
      }
    };

    Worker3
    make_worker(const TensorGrid<3>                           &grid,
                const TensorBasis<3>                          &basis,
                const JumpKernel<3>                           &kernel,
                const double                                   velocity_unit,
                const double                                   time_unit,
                const std::function<double(const Point<3> &)> &weight,
                const InnerRule3D                             &rule)
    {
      return Worker3{grid,
                     basis,
                     kernel,
                     velocity_unit,
                     time_unit * velocity_unit * velocity_unit * velocity_unit,
                     kernel.width() / velocity_unit,
                     weight,
                     rule,
                     {},
                     std::vector<double>(basis.size()),
                     0,
                     std::vector<double>(basis.size()),
                     {},
                     {},
                     {},
                     {},
                     {},
                     {},
                     {},
                     0,
                     {},
                     nullptr,
                     nullptr};
    }
  } // namespace

  InnerRule3D
  InnerRule3D::refined(const unsigned int level) const
  {
    InnerRule3D r = *this;
    r.eta *= 1 + 0.5 * level;
    r.box_points += 2 * level;
    r.face_points += 2 * level;
    r.radial_points += 2 * level;
    r.points_per_width *= 1 + 0.5 * level;
    return r;
  }

  template <>
  JumpAssemblyStatistics
  assemble_jump_kernel<3>(const DoFHandler<3>                           &dof_handler,
                          const FE_Q<3>                                 &fe,
                          const JumpKernel<3>                           &kernel,
                          const double                                   velocity_unit,
                          const double                                   time_unit,
                          const std::function<double(const Point<3> &)> &weight,
                          SparseMatrix<double>                          &K,
                          const bool                                     progress)
  {
    const TensorBasis<3> basis(fe);
    const InnerRule3D    rule;
    return jump_assembly::assemble_by_source_cell<3>(
        dof_handler,
        fe,
        kernel,
        velocity_unit,
        K,
        progress,
        [&](const TensorGrid<3> &grid) {
          return make_worker(
              grid, basis, kernel, velocity_unit, time_unit, weight, rule);
        });
  }

  JumpPointIntegral
  jump_point_integral(const DoFHandler<3>  &dof_handler,
                      const FE_Q<3>        &fe,
                      const JumpKernel<3>  &kernel,
                      const Point<3>       &source,
                      const Vector<double> &coefficients,
                      const InnerRule3D    &rule)
  {
    const TensorGrid<3>                           grid(dof_handler);
    const TensorBasis<3>                          basis(fe);
    const std::function<double(const Point<3> &)> one = [](const Point<3> &)
    { return 1.0; };
    Worker3          w = make_worker(grid, basis, kernel, 1.0, 1.0, one, rule);
    std::vector<int> numbering(dof_handler.n_dofs());
    for (unsigned int i = 0; i < numbering.size(); ++i)
      numbering[i] = i;
    std::vector<double>                  gain(dof_handler.n_dofs());
    std::vector<types::global_dof_index> target_dofs(fe.n_dofs_per_cell());
    w.set_source(source);
    JumpPointIntegral result;
    result.rate = w.all_targets(numbering, gain, target_dofs);
    for (unsigned int i = 0; i < gain.size(); ++i)
      result.gain += coefficients(i) * gain[i];
    result.evaluations = w.evaluations;
    return result;
  }
} // namespace granbath
