// P_map.csv and P_radial.csv: the FE density on a grid and its radial
// profile (fe/density_map.h, docs/plots.md).

#include <fe/density_map.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace granbath
{
  DensityEvaluator::DensityEvaluator(const FokkerPlanckProblem    &problem_,
                                     const dealii::Vector<double> &h_)
      : problem(problem_), h(h_), dofs(problem_.get_fe().n_dofs_per_cell())
  {
    // The cells are axis-aligned rectangles of a tensor-product mesh: the
    // sorted distinct vertex coordinates per axis index them.
    const auto &dof_handler = problem.get_dof_handler();
    for (const auto &cell : dof_handler.active_cell_iterators())
      for (unsigned int d = 0; d < 2; ++d)
      {
        vertices[d].push_back(cell->vertex(0)[d]);
        vertices[d].push_back(cell->vertex(3)[d]);
      }
    for (auto &axis : vertices)
    {
      std::sort(axis.begin(), axis.end());
      axis.erase(std::unique(axis.begin(), axis.end()), axis.end());
    }
    const std::size_t nx = vertices[0].size() - 1, ny = vertices[1].size() - 1;
    cells.resize(nx * ny);
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      const auto ix =
          std::lower_bound(vertices[0].begin(), vertices[0].end(), cell->vertex(0)[0]) -
          vertices[0].begin();
      const auto iy =
          std::lower_bound(vertices[1].begin(), vertices[1].end(), cell->vertex(0)[1]) -
          vertices[1].begin();
      cells[iy * nx + ix] = cell;
    }
    Assert(nx * ny == problem.n_cells(),
           dealii::ExcMessage("the velocity mesh is not a tensor product"));
  }

  std::array<std::array<double, 2>, 2>
  DensityEvaluator::box() const
  {
    const double                         v_s = problem.units().velocity;
    std::array<std::array<double, 2>, 2> b{};
    for (unsigned int d = 0; d < 2; ++d)
      b[d] = {{vertices[d].front() * v_s, vertices[d].back() * v_s}};
    return b;
  }

  double
  DensityEvaluator::operator()(const Vec2 &V) const
  {
    const double           v_s = problem.units().velocity;
    const dealii::Point<2> v(V[0] / v_s, V[1] / v_s);
    for (unsigned int d = 0; d < 2; ++d)
      if (!(v[d] >= vertices[d].front() && v[d] <= vertices[d].back()))
        return std::numeric_limits<double>::quiet_NaN();
    return scaled(v) / (v_s * v_s);
  }

  double
  DensityEvaluator::scaled(const dealii::Point<2> &v) const
  {
    std::array<std::size_t, 2> index{};
    for (unsigned int d = 0; d < 2; ++d)
    {
      const auto &axis = vertices[d];
      if (!(v[d] >= axis.front() && v[d] <= axis.back()))
        return 0;
      // The cell [axis[i], axis[i + 1]] holding v (the last one for the top edge).
      const auto upper = std::upper_bound(axis.begin(), axis.end(), v[d]);
      index[d] = std::min<std::size_t>(upper - axis.begin(), axis.size() - 1) - 1;
    }
    const auto            &cell = cells[index[1] * (vertices[0].size() - 1) + index[0]];
    const dealii::Point<2> lo = cell->vertex(0), hi = cell->vertex(3);
    const dealii::Point<2> unit((v[0] - lo[0]) / (hi[0] - lo[0]),
                                (v[1] - lo[1]) / (hi[1] - lo[1]));
    cell->get_dof_indices(dofs);
    const auto &fe    = problem.get_fe();
    double      value = 0;
    for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
      value += h(dofs[i]) * fe.shape_value(i, unit);
    return problem.weight_at(v) * value;
  }

  DensityMap
  density_map(const DensityEvaluator &P,
              const Vec2             &centre,
              const double            half_width,
              const unsigned int      n)
  {
    const auto box = P.box();
    DensityMap map;
    for (unsigned int d = 0; d < 2; ++d)
    {
      const double lo   = std::max(centre[d] - half_width, box[d][0]);
      const double hi   = std::min(centre[d] + half_width, box[d][1]);
      auto        &axis = d == 0 ? map.V_x : map.V_y;
      for (unsigned int i = 0; i < n; ++i)
        axis.push_back(lo + (hi - lo) * i / (n - 1));
    }
    for (const double v_y : map.V_y)
      for (const double v_x : map.V_x)
        map.P.push_back(P({{v_x, v_y}}));
    return map;
  }

  RadialProfile
  radial_profile(const DensityEvaluator &P,
                 const Vec2             &centre,
                 const double            max_radius,
                 const unsigned int      n_radii,
                 const unsigned int      n_angles,
                 const double            M,
                 const double            T_run,
                 const double            T_theory)
  {
    const auto box    = P.box();
    double     inside = max_radius;
    for (unsigned int d = 0; d < 2; ++d)
      inside = std::min({inside, centre[d] - box[d][0], box[d][1] - centre[d]});
    inside *= 1 - 1e-12; // the circle's points stay inside despite round-off
    RadialProfile profile;
    profile.centre      = centre;
    profile.n_angles    = n_angles;
    const auto gaussian = [M](const double r, const double T)
    { return M / (2 * M_PI * T) * std::exp(-M * r * r / (2 * T)); };
    for (unsigned int k = 0; k < n_radii; ++k)
    {
      const double r   = std::max(inside, 0.0) * k / (n_radii - 1);
      double       sum = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (unsigned int j = 0; j < n_angles; ++j)
      {
        const double angle = 2 * M_PI * j / n_angles;
        const double p =
            P({{centre[0] + r * std::cos(angle), centre[1] + r * std::sin(angle)}});
        sum += p;
        lo = std::min(lo, p);
        hi = std::max(hi, p);
      }
      profile.radius.push_back(r);
      profile.P_mean.push_back(sum / n_angles);
      profile.P_min.push_back(lo);
      profile.P_max.push_back(hi);
      profile.gaussian_run.push_back(gaussian(r, T_run));
      profile.gaussian_theory.push_back(gaussian(r, T_theory));
    }
    return profile;
  }

  std::string
  density_map_csv(const DensityMap &map)
  {
    std::ostringstream csv;
    csv << "V_x,V_y,P\n" << std::setprecision(10);
    for (std::size_t j = 0; j < map.V_y.size(); ++j)
      for (std::size_t i = 0; i < map.V_x.size(); ++i)
        csv << map.V_x[i] << ',' << map.V_y[j] << ',' << map.P[j * map.V_x.size() + i]
            << '\n';
    return csv.str();
  }

  std::string
  radial_profile_csv(const RadialProfile &profile)
  {
    std::ostringstream csv;
    csv << "radius,P_mean,P_min,P_max,P_gaussian_run,P_gaussian_theory\n"
        << std::setprecision(17);
    for (std::size_t k = 0; k < profile.radius.size(); ++k)
      csv << profile.radius[k] << ',' << profile.P_mean[k] << ',' << profile.P_min[k]
          << ',' << profile.P_max[k] << ',' << profile.gaussian_run[k] << ','
          << profile.gaussian_theory[k] << '\n';
    return csv.str();
  }
} // namespace granbath
