// FokkerPlanckProblem::density_slice: P on the V_x axis, for the plots
// (docs/plots.md). A file of its own so that solver/fokker_planck.cc stays as it is.

#include <solver/density_slice.h>
#include <solver/fokker_planck.h>
#include <solver/fokker_planck_parts.h>

#include <deal.II/base/geometry_info.h>
#include <deal.II/base/utilities.h>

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

  template <int dim>
  DensitySlice
  FokkerPlanckProblem<dim>::density_slice(const dealii::Vector<double> &h) const
  {
    // The cells are axis-aligned boxes, so the map to the unit cell is
    // affine per axis (as in density()); P' = w h in scaled units. The line
    // is the V_x axis: every other component 0.
    const unsigned int                           n = 2 * fe.degree + 1;
    std::vector<dealii::types::global_dof_index> dofs(fe.n_dofs_per_cell());
    std::vector<std::pair<double, double>>       points; // (v_x, P') scaled
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      const dealii::Point<dim> lo = cell->vertex(0),
                               hi = cell->vertex(
                                   dealii::GeometryInfo<dim>::vertices_per_cell - 1);
      // Each point once: the line in [lo, hi), or on the domain's top face.
      dealii::Point<dim> unit;
      bool               on_line = true;
      for (unsigned int d = 1; d < dim; ++d)
      {
        if (0 < lo[d] || 0 > hi[d] || (0 == hi[d] && hi[d] < box[d][1]))
          on_line = false;
        unit[d] = (0 - lo[d]) / (hi[d] - lo[d]);
      }
      if (!on_line)
        continue;
      cell->get_dof_indices(dofs);
      for (unsigned int k = 0; k < n; ++k)
      {
        unit[0] = static_cast<double>(k) / (n - 1);
        dealii::Point<dim> v;
        v[0]         = lo[0] + unit[0] * (hi[0] - lo[0]);
        double value = 0;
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
    const double v_s          = scaled.velocity;
    const double density_unit = 1 / dealii::Utilities::fixed_power<dim>(v_s);
    DensitySlice slice;
    for (const auto &[v_x, P] : points)
    {
      dealii::Point<dim> v;
      v[0] = v_x;
      slice.V_x.push_back(v_x * v_s);
      slice.P.push_back(P * density_unit);
      slice.gaussian.push_back(gaussian<dim>(v, reference_mean, 1.0) * density_unit);
    }
    return slice;
  }

  template DensitySlice
  FokkerPlanckProblem<2>::density_slice(const dealii::Vector<double> &) const;
  template DensitySlice
  FokkerPlanckProblem<3>::density_slice(const dealii::Vector<double> &) const;
} // namespace granbath
