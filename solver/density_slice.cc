// FokkerPlanckProblem::density_slice: P on the line V_y = 0, for the plots
// (docs/plots.md). A file of its own so that solver/fokker_planck.cc stays as it is.

#include <solver/density_slice.h>
#include <solver/fokker_planck.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <utility>

namespace granbath
{
  std::string
  density_slice_csv(const DensitySlice &slice, const DensitySlice *initial)
  {
    std::ostringstream csv;
    csv << "V_x,P,P_gaussian" << (initial ? ",P_initial" : "") << '\n'
        << std::setprecision(17);
    for (std::size_t i = 0; i < slice.V_x.size(); ++i)
    {
      csv << slice.V_x[i] << ',' << slice.P[i] << ',' << slice.gaussian[i];
      if (initial)
        csv << ',' << initial->P[i];
      csv << '\n';
    }
    return csv.str();
  }

  DensitySlice
  FokkerPlanckProblem::density_slice(const dealii::Vector<double> &h) const
  {
    // The cells are axis-aligned rectangles, so the map to the unit cell is
    // affine per axis (as in density()); P' = w h in scaled units.
    const double                                 v_y = 0;
    const unsigned int                           n   = 2 * fe.degree + 1;
    std::vector<dealii::types::global_dof_index> dofs(fe.n_dofs_per_cell());
    std::vector<std::pair<double, double>>       points; // (v_x, P') scaled
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      const dealii::Point<2> lo = cell->vertex(0), hi = cell->vertex(3);
      // Each point once: the line in [lo, hi), or on the domain's top edge.
      if (v_y < lo[1] || v_y > hi[1] || (v_y == hi[1] && hi[1] < box[1][1]))
        continue;
      cell->get_dof_indices(dofs);
      const double y = (v_y - lo[1]) / (hi[1] - lo[1]);
      for (unsigned int k = 0; k < n; ++k)
      {
        const dealii::Point<2> unit(static_cast<double>(k) / (n - 1), y);
        const dealii::Point<2> v(lo[0] + unit[0] * (hi[0] - lo[0]), v_y);
        double                 value = 0;
        for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
          value += h(dofs[i]) * fe.shape_value(i, unit);
        points.emplace_back(v[0], weight(v) * value);
      }
    }
    std::sort(points.begin(), points.end());
    // A vertex shared by two cells: its two evaluations agree (continuous
    // elements); keep one.
    points.erase(std::unique(points.begin(),
                             points.end(),
                             [](const auto &a, const auto &b)
                             { return a.first == b.first; }),
                 points.end());
    const double v_s = scaled.velocity, density_unit = 1 / (v_s * v_s);
    DensitySlice slice;
    for (const auto &[v_x, P] : points)
    {
      const double dx = v_x - reference_mean[0], dy = v_y - reference_mean[1];
      slice.V_x.push_back(v_x * v_s);
      slice.P.push_back(P * density_unit);
      slice.gaussian.push_back(std::exp(-(dx * dx + dy * dy) / 2) / (2 * M_PI) *
                               density_unit);
    }
    return slice;
  }
} // namespace granbath
