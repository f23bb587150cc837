// P_map.csv and P_radial.csv: the FE density on a grid and its radial
// profile (solver/density_map.h, docs/plots.md).

#include <solver/density_map.h>

#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/mapping_q1.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace granbath
{
  template <int dim>
  DensityEvaluator<dim>::DensityEvaluator(const FokkerPlanckProblem<dim> &problem_,
                                          const dealii::Vector<double>   &h_)
      : problem(problem_), h(h_), locator(problem_.get_dof_handler())
  {
    const unsigned int n_local = problem.get_fe().n_dofs_per_cell();
    std::vector<dealii::types::global_dof_index> local(n_local);
    dofs.resize(locator.cells().size() * n_local);
    for (std::size_t c = 0; c < locator.cells().size(); ++c)
    {
      locator.cells()[c]->get_dof_indices(local);
      std::copy(local.begin(), local.end(), dofs.begin() + c * n_local);
    }
  }

  template <int dim>
  std::array<std::array<double, 2>, dim>
  DensityEvaluator<dim>::box() const
  {
    const double v_s = problem.units().velocity;
    auto         b   = locator.box();
    for (auto &axis : b)
      for (double &x : axis)
        x *= v_s;
    return b;
  }

  template <int dim>
  double
  DensityEvaluator<dim>::operator()(const Vec<dim> &V) const
  {
    const double       v_s = problem.units().velocity;
    dealii::Point<dim> v;
    for (unsigned int d = 0; d < dim; ++d)
      v[d] = V[d] / v_s;
    if (!locator.locate(v))
      return std::numeric_limits<double>::quiet_NaN();
    return scaled(v) / dealii::Utilities::fixed_power<dim>(v_s);
  }

  template <int dim>
  double
  DensityEvaluator<dim>::scaled(const dealii::Point<dim> &v) const
  {
    const auto where = locator.locate(v);
    if (!where)
      return 0;
    const auto        &fe        = problem.get_fe();
    const unsigned int n_local   = fe.n_dofs_per_cell();
    const auto        *cell_dofs = dofs.data() + std::size_t(where->index) * n_local;
    double             value     = 0;
    for (unsigned int i = 0; i < n_local; ++i)
      value += h(cell_dofs[i]) * fe.shape_value(i, where->unit);
    return problem.weight_at(v) * value;
  }

  template class DensityEvaluator<2>;
  template class DensityEvaluator<3>;

  template <int dim>
  DensityMap
  density_map(const DensityEvaluator<dim> &P,
              const Vec<dim>              &centre,
              const double                 half_width,
              const unsigned int           n)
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
    Vec<dim> V = centre;
    for (const double v_y : map.V_y)
      for (const double v_x : map.V_x)
      {
        V[0] = v_x;
        V[1] = v_y;
        map.P.push_back(P(V));
      }
    return map;
  }

  namespace
  {
    /// The directions of the radial profile's angular mean with their
    /// weights (summing to 1): the trapezoid rule on the circle; on the
    /// sphere, the trapezoid rule in the azimuth times the midpoint rule in
    /// the polar angle weighted by sin(theta).
    template <int dim>
    std::vector<std::pair<Vec<dim>, double>>
    sphere_directions(const unsigned int n_angles)
    {
      std::vector<std::pair<Vec<dim>, double>> directions;
      double                                   total = 0;
      const unsigned int n_polar = dim == 2 ? 1 : std::max(1u, n_angles / 2);
      for (unsigned int i = 0; i < n_polar; ++i)
      {
        const double theta = dim == 2 ? M_PI / 2 : M_PI * (i + 0.5) / n_polar;
        for (unsigned int j = 0; j < n_angles; ++j)
        {
          const double phi = 2 * M_PI * j / n_angles;
          Vec<dim>     e;
          e[0] = std::sin(theta) * std::cos(phi);
          e[1] = std::sin(theta) * std::sin(phi);
          if constexpr (dim == 3)
            e[2] = std::cos(theta);
          directions.emplace_back(e, std::sin(theta));
          total += std::sin(theta);
        }
      }
      for (auto &d : directions)
        d.second /= total;
      return directions;
    }
  } // namespace

  template <int dim>
  RadialProfile
  radial_profile(const DensityEvaluator<dim> &P,
                 const Vec<dim>              &centre,
                 const double                 max_radius,
                 const unsigned int           n_radii,
                 const unsigned int           n_angles,
                 const double                 M,
                 const double                 T_run,
                 const double                 T_theory)
  {
    const auto box    = P.box();
    double     inside = max_radius;
    for (unsigned int d = 0; d < dim; ++d)
      inside = std::min({inside, centre[d] - box[d][0], box[d][1] - centre[d]});
    inside *= 1 - 1e-12; // the sphere's points stay inside despite round-off
    RadialProfile profile;
    profile.centre.assign(centre.begin(), centre.end());
    profile.n_angles      = n_angles;
    const auto directions = sphere_directions<dim>(n_angles);
    const auto gaussian   = [M](const double r, const double T) {
      return std::pow(M / (2 * M_PI * T), 0.5 * dim) * std::exp(-M * r * r / (2 * T));
    };
    for (unsigned int k = 0; k < n_radii; ++k)
    {
      const double r    = std::max(inside, 0.0) * k / (n_radii - 1);
      double       mean = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const auto &[e, w] : directions)
      {
        Vec<dim> V;
        for (unsigned int d = 0; d < dim; ++d)
          V[d] = centre[d] + r * e[d];
        const double p = P(V);
        mean += w * p;
        lo = std::min(lo, p);
        hi = std::max(hi, p);
      }
      profile.radius.push_back(r);
      profile.P_mean.push_back(mean);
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

  template DensityMap
  density_map<2>(const DensityEvaluator<2> &, const Vec<2> &, double, unsigned int);
  template DensityMap
  density_map<3>(const DensityEvaluator<3> &, const Vec<3> &, double, unsigned int);
  template RadialProfile
  radial_profile<2>(const DensityEvaluator<2> &,
                    const Vec<2> &,
                    double,
                    unsigned int,
                    unsigned int,
                    double,
                    double,
                    double);
  template RadialProfile
  radial_profile<3>(const DensityEvaluator<3> &,
                    const Vec<3> &,
                    double,
                    unsigned int,
                    unsigned int,
                    double,
                    double,
                    double);

  template <int dim>
  std::string
  support_point_density_csv(const FokkerPlanckProblem<dim> &problem,
                            const dealii::Vector<double>   &h)
  {
    // The element is nodal (FE_Q): the unknown at a support point is the
    // field there, P = w h.
    const auto                     &dofs = problem.get_dof_handler();
    std::vector<dealii::Point<dim>> points(dofs.n_dofs());
    dealii::DoFTools::map_dofs_to_support_points(
        dealii::MappingQ1<dim>(), dofs, points);
    const double       v_s     = problem.units().velocity;
    const double       density = dealii::Utilities::fixed_power<dim>(v_s);
    std::ostringstream csv;
    csv << (dim == 2 ? "V_x,V_y,P\n" : "V_x,V_y,V_z,P\n") << std::setprecision(17);
    for (std::size_t i = 0; i < points.size(); ++i)
    {
      for (unsigned int d = 0; d < dim; ++d)
        csv << points[i][d] * v_s << ',';
      csv << problem.weight_at(points[i]) * h(i) / density << '\n';
    }
    return csv.str();
  }

  template std::string
  support_point_density_csv<2>(const FokkerPlanckProblem<2> &,
                               const dealii::Vector<double> &);
  template std::string
  support_point_density_csv<3>(const FokkerPlanckProblem<3> &,
                               const dealii::Vector<double> &);
} // namespace granbath
