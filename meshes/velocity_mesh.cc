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

  std::array<std::array<double, 2>, 2>
  covering_box(const std::vector<std::array<double, 3>> &pairs, const double n_sigmas)
  {
    std::array<std::array<double, 2>, 2> box{{{{1e300, -1e300}}, {{1e300, -1e300}}}};
    for (const auto &p : pairs)
      for (unsigned int d = 0; d < 2; ++d)
      {
        box[d][0] = std::min(box[d][0], p[d] - n_sigmas * p[2]);
        box[d][1] = std::max(box[d][1], p[d] + n_sigmas * p[2]);
      }
    return box;
  }

  std::array<AxisLayout, 2>
  velocity_axes(const MeshSettings                       &m,
                const std::array<double, 2>              &centre,
                const std::vector<std::array<double, 3>> &covered,
                const std::optional<double>               tail_radius,
                const bool                                resolve_reference)
  {
    std::array<std::array<double, 2>, 2> domain;
    if (m.half_width > 0)
    {
      for (unsigned int d = 0; d < 2; ++d)
        domain[d] = {{centre[d] - m.half_width, centre[d] + m.half_width}};
    }
    else
    {
      domain = covering_box(covered, m.n_sigmas);
      // Heavy-tailed effects (power laws): also cover the radius that leaves
      // at most their tolerance of the fourth moment outside; the graded mesh
      // keeps the far region cheap.
      if (tail_radius)
        for (unsigned int d = 0; d < 2; ++d)
          domain[d] = {{std::min(domain[d][0], centre[d] - *tail_radius),
                        std::max(domain[d][1], centre[d] + *tail_radius)}};
    }
    std::array<std::array<double, 2>, 2> core = domain;
    if (m.core_half_width > 0)
      for (unsigned int d = 0; d < 2; ++d)
        core[d] = {{centre[d] - m.core_half_width, centre[d] + m.core_half_width}};
    else if (m.half_width == 0 && m.core_sigmas < m.n_sigmas)
      core = covering_box(covered, m.core_sigmas);
    // Resolve the narrowest distribution the run carries: a start colder
    // than the stationary state needs proportionally smaller cells.
    double narrowest = resolve_reference ? 1.0 : std::numeric_limits<double>::max();
    for (const auto &c : covered)
      narrowest = std::min(narrowest, c[2]);
    std::array<AxisLayout, 2> axes;
    for (unsigned int d = 0; d < 2; ++d)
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

  void
  make_velocity_mesh(dealii::Triangulation<2> &tria,
                     const AxisLayout         &x,
                     const AxisLayout         &y)
  {
    const std::vector<std::vector<double>> steps = {cell_widths(x), cell_widths(y)};
    dealii::GridGenerator::subdivided_hyper_rectangle(
        tria,
        steps,
        dealii::Point<2>(x.lower, y.lower),
        dealii::Point<2>(x.upper, y.upper));
  }
} // namespace granbath::meshes
