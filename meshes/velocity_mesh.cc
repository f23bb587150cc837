#include "velocity_mesh.h"

#include <deal.II/grid/grid_generator.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace granbath::meshes
{
  namespace
  {
    /// Widths from 0 outwards over a length L: start at h, grow by g, and make
    /// the sequence sum to L exactly by stretching uniformly.
    std::vector<double>
    graded(const double length, const double h, const double g)
    {
      std::vector<double> w;
      if (length <= 0)
        return w;
      double sum = 0, width = h;
      while (sum + 0.5 * width < length)
      {
        w.push_back(width);
        sum += width;
        width *= g;
      }
      if (w.empty())
        w.push_back(length), sum = length;
      for (auto &x : w)
        x *= length / sum;
      return w;
    }
  } // namespace

  std::vector<double>
  cell_widths(const AxisLayout &a)
  {
    const double       core_lower = std::max(a.lower, a.core_lower);
    const double       core_upper = std::min(a.upper, a.core_upper);
    const unsigned int n_core =
        std::max(1u,
                 static_cast<unsigned int>(
                     std::ceil((core_upper - core_lower) / a.cell_width - 1e-9)));
    std::vector<double> widths;
    auto left = graded(core_lower - a.lower, a.cell_width * a.grading, a.grading);
    std::reverse(left.begin(), left.end());
    widths.insert(widths.end(), left.begin(), left.end());
    for (unsigned int i = 0; i < n_core; ++i)
      widths.push_back((core_upper - core_lower) / n_core);
    const auto right =
        graded(a.upper - core_upper, a.cell_width * a.grading, a.grading);
    widths.insert(widths.end(), right.begin(), right.end());
    return widths;
  }

  template <int dim>
  std::array<std::array<double, 2>, dim>
  covering_box(const std::vector<std::array<double, dim + 1>> &covered,
               const double                                    n_sigmas)
  {
    std::array<std::array<double, 2>, dim> box;
    box.fill({{1e300, -1e300}});
    for (const auto &p : covered)
      for (unsigned int d = 0; d < dim; ++d)
      {
        box[d][0] = std::min(box[d][0], p[d] - n_sigmas * p[dim]);
        box[d][1] = std::max(box[d][1], p[d] + n_sigmas * p[dim]);
      }
    return box;
  }

  template <int dim>
  std::array<AxisLayout, dim>
  velocity_axes(const MeshSettings                             &m,
                const std::array<double, dim>                  &centre,
                const std::vector<std::array<double, dim + 1>> &covered,
                const std::optional<double>                     tail_radius,
                const bool                                      resolve_reference)
  {
    std::array<std::array<double, 2>, dim> domain;
    if (m.half_width > 0)
    {
      for (unsigned int d = 0; d < dim; ++d)
        domain[d] = {{centre[d] - m.half_width, centre[d] + m.half_width}};
    }
    else
    {
      domain = covering_box<dim>(covered, m.n_sigmas);
      // Heavy-tailed effects (power laws): also cover the radius that leaves
      // at most their tolerance of the fourth moment outside; the graded mesh
      // keeps the far region cheap.
      if (tail_radius)
        for (unsigned int d = 0; d < dim; ++d)
          domain[d] = {{std::min(domain[d][0], centre[d] - *tail_radius),
                        std::max(domain[d][1], centre[d] + *tail_radius)}};
    }
    std::array<std::array<double, 2>, dim> core = domain;
    if (m.core_half_width > 0)
      for (unsigned int d = 0; d < dim; ++d)
        core[d] = {{centre[d] - m.core_half_width, centre[d] + m.core_half_width}};
    else if (m.half_width == 0 && m.core_sigmas < m.n_sigmas)
      core = covering_box<dim>(covered, m.core_sigmas);
    // Resolve the narrowest distribution the run carries: a start colder
    // than the stationary state needs proportionally smaller cells.
    double narrowest = resolve_reference ? 1.0 : std::numeric_limits<double>::max();
    for (const auto &c : covered)
      narrowest = std::min(narrowest, c[dim]);
    std::array<AxisLayout, dim> axes;
    for (unsigned int d = 0; d < dim; ++d)
    {
      axes[d].lower      = domain[d][0];
      axes[d].upper      = domain[d][1];
      axes[d].core_lower = core[d][0];
      axes[d].core_upper = core[d][1];
      axes[d].cell_width = narrowest / m.cells_per_thermal_speed;
      axes[d].grading    = m.grading;
    }
    return axes;
  }

  template <int dim>
  void
  make_velocity_mesh(dealii::Triangulation<dim>        &tria,
                     const std::array<AxisLayout, dim> &axes)
  {
    std::vector<std::vector<double>> steps;
    dealii::Point<dim>               lower, upper;
    for (unsigned int d = 0; d < dim; ++d)
    {
      steps.push_back(cell_widths(axes[d]));
      lower[d] = axes[d].lower;
      upper[d] = axes[d].upper;
    }
    dealii::GridGenerator::subdivided_hyper_rectangle(tria, steps, lower, upper);
  }

  // The velocity spaces granbath solves in: the plane (d = 2) and space.
  template std::array<std::array<double, 2>, 2>
  covering_box<2>(const std::vector<std::array<double, 3>> &, double);
  template std::array<std::array<double, 2>, 3>
  covering_box<3>(const std::vector<std::array<double, 4>> &, double);
  template std::array<AxisLayout, 2>
  velocity_axes<2>(const MeshSettings &,
                   const std::array<double, 2> &,
                   const std::vector<std::array<double, 3>> &,
                   std::optional<double>,
                   bool);
  template std::array<AxisLayout, 3>
  velocity_axes<3>(const MeshSettings &,
                   const std::array<double, 3> &,
                   const std::vector<std::array<double, 4>> &,
                   std::optional<double>,
                   bool);
  template void
  make_velocity_mesh<2>(dealii::Triangulation<2> &, const std::array<AxisLayout, 2> &);
  template void
  make_velocity_mesh<3>(dealii::Triangulation<3> &, const std::array<AxisLayout, 3> &);
} // namespace granbath::meshes
