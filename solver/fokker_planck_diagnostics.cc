// FokkerPlanckProblem: observables of a state, P at a point, VTU output.
#include <solver/fokker_planck.h>
#include <solver/fokker_planck_parts.h>

#include <solver/density_map.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/data_postprocessor.h>

#include <cmath>
#include <fstream>
#include <limits>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// Whether \p v lies in the outer shell of the domain \p box: beyond 80%
    /// of the half width along some axis.
    template <int dim>
    bool
    in_outer_shell(const std::array<std::array<double, 2>, dim> &box,
                   const Point<dim>                             &v)
    {
      for (unsigned int k = 0; k < dim; ++k)
      {
        const double mid  = 0.5 * (box[k][0] + box[k][1]);
        const double half = 0.5 * (box[k][1] - box[k][0]);
        if (std::abs(v[k] - mid) > 0.8 * half)
          return true;
      }
      return false;
    }
  } // namespace

  template <int dim>
  double
  FokkerPlanckProblem<dim>::l2_distance(
      const Vector<double>                            &h,
      const std::function<double(const Point<dim> &)> &density) const
  {
    const QGauss<dim> quadrature(fe.degree + 3);
    FEValues<dim>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    std::vector<double> values(quadrature.size());
    double              sum = 0;
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      fe_values.get_function_values(h, values);
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const Point<dim> &v    = fe_values.quadrature_point(q);
        const double      diff = weight(v) * values[q] - density(v);
        sum += diff * diff * fe_values.JxW(q);
      }
    }
    return std::sqrt(sum);
  }

  template <int dim>
  double
  FokkerPlanckProblem<dim>::density(const Vector<double> &h, const Vec<dim> &V) const
  {
    return DensityEvaluator<dim>(*this, h)(V);
  }

  template <int dim>
  std::pair<Vec<dim>, double>
  FokkerPlanckProblem<dim>::exact_gaussian(const double t) const
  {
    // Exact OU transient in scaled units (a = -(v - mu), B = 1).
    Vec<dim> exact_mean{};
    double   exact_variance = 1;
    if (exact_transient)
    {
      const double decay = std::exp(-t);
      for (unsigned int i = 0; i < dim; ++i)
        exact_mean[i] =
            reference_mean[i] +
            (scene.initial.mean[i] / scaled.velocity - reference_mean[i]) * decay;
      exact_variance =
          1 + (scene.initial.temperature / scaled.T_ref - 1) * decay * decay;
    }
    return {exact_mean, exact_variance};
  }

  template <int dim>
  double
  FokkerPlanckProblem<dim>::exact_transient_l1_bound(const double t) const
  {
    if (!exact_transient)
      return std::numeric_limits<double>::infinity();
    // KL(N(mu, s^2 I) || N(mu_st, I)) in d dimensions:
    // (d/2) (s^2 - 1 - ln s^2) + |mu - mu_st|^2 / 2, and ||p - q||_1 <= sqrt(2 KL).
    const auto [mean, variance] = exact_gaussian(t);
    double shift2               = 0;
    for (unsigned int i = 0; i < dim; ++i)
      shift2 += (mean[i] - reference_mean[i]) * (mean[i] - reference_mean[i]);
    // x - ln(1 + x) by its series where the difference would cancel.
    const double x = variance - 1;
    const double kl =
        dim / 2.0 * (std::abs(x) < 1e-4 ? x * x * (0.5 - x / 3) : x - std::log1p(x)) +
        shift2 / 2;
    return std::sqrt(2 * std::max(kl, 0.0));
  }

  template <int dim>
  std::pair<double, Vec<dim>>
  FokkerPlanckProblem<dim>::mass_and_mean(const Vector<double> &h) const
  {
    const QGauss<dim> quadrature(fe.degree + 3);
    FEValues<dim>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    std::vector<double> values(quadrature.size());
    double              m0 = 0;
    Vec<dim>            m1{};
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      fe_values.get_function_values(h, values);
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const Point<dim> &v = fe_values.quadrature_point(q);
        const double      P = weight(v) * values[q] * fe_values.JxW(q);
        m0 += P;
        for (unsigned int i = 0; i < dim; ++i)
          m1[i] += v[i] * P;
      }
    }
    for (auto &m : m1)
      m /= m0;
    return {m0, m1};
  }

  template <int dim>
  Diagnostics
  FokkerPlanckProblem<dim>::diagnostics(const Vector<double> &h, const double t) const
  {
    const QGauss<dim> quadrature(fe.degree + 3);
    FEValues<dim>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    std::vector<double> values(quadrature.size());

    Diagnostics d{};
    d.t                                     = t * scaled.time;
    const auto [exact_mean, exact_variance] = exact_gaussian(t);
    // Pass 1: mass and mean; pass 2: central moments, positivity, distances.
    const auto [m0, mean] = mass_and_mean(h);

    double c2 = 0, c4 = 0, l1s = 0, l2s = 0, l1e = 0, l2e = 0, norm_exact = 0;
    double energy = 0, energy_scale = 0, shell_mass = 0, shell_c4 = 0;
    d.min_P = std::numeric_limits<double>::max();
    d.max_P = -std::numeric_limits<double>::max();
    // The effects' energy rates at the quadrature points: time independent,
    // so evaluated once (at the first call) for every later one.
    std::call_once(energy_rate_once,
                   [&]()
                   {
                     energy_rate_cache.reserve(triangulation.n_active_cells() *
                                               quadrature.size());
                     energy_rate_abs_cache.reserve(energy_rate_cache.capacity());
                     for (const auto &cell : dof_handler.active_cell_iterators())
                     {
                       fe_values.reinit(cell);
                       for (unsigned int q = 0; q < quadrature.size(); ++q)
                       {
                         const Point<dim> &v = fe_values.quadrature_point(q);
                         Vec<dim>          V;
                         for (unsigned int i = 0; i < dim; ++i)
                           V[i] = v[i] * scaled.velocity;
                         double rate = 0, magnitude = 0;
                         for (const auto &e : effects)
                         {
                           const double r = e->energy_rate(V);
                           rate += r;
                           magnitude += std::abs(r);
                         }
                         energy_rate_cache.push_back(rate);
                         energy_rate_abs_cache.push_back(magnitude);
                       }
                     }
                   });
    std::size_t point = 0;
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      fe_values.get_function_values(h, values);
      for (unsigned int q = 0; q < quadrature.size(); ++q, ++point)
      {
        const Point<dim> &v  = fe_values.quadrature_point(q);
        const double      P  = weight(v) * values[q];
        const double      dx = fe_values.JxW(q);
        double            r2 = 0;
        for (unsigned int i = 0; i < dim; ++i)
          r2 += (v[i] - mean[i]) * (v[i] - mean[i]);
        c2 += r2 * P * dx;
        c4 += r2 * r2 * P * dx;
        if (in_outer_shell<dim>(box, v))
        {
          shell_mass += std::abs(P) * dx;
          shell_c4 += r2 * r2 * std::abs(P) * dx;
        }
        d.min_P = std::min(d.min_P, P);
        d.max_P = std::max(d.max_P, P);
        if (P < 0)
          d.negative_mass += P * dx;
        energy += energy_rate_cache[point] * P * dx;
        energy_scale += energy_rate_abs_cache[point] * std::abs(P) * dx;
        const double G = gaussian<dim>(v, reference_mean, 1.0);
        l1s += std::abs(P - G) * dx;
        l2s += (P - G) * (P - G) * dx;
        if (exact_transient)
        {
          const double E = gaussian<dim>(v, exact_mean, exact_variance);
          l1e += std::abs(P - E) * dx;
          l2e += (P - E) * (P - E) * dx;
          norm_exact += E * E * dx;
        }
      }
    }
    d.boundary_probability         = shell_mass / m0;
    d.boundary_fourth_moment_share = shell_c4 / c4;
    c2 /= m0;
    c4 /= m0;
    // The conserved discrete mass is c^T h (the assembly's quadrature); the
    // moments above use a finer rule and are normalised by their own m0.
    d.mass = mass_functional * h;
    for (const double m : mean)
      d.mean_velocity.push_back(m * scaled.velocity);
    // a2 = d <c^4> / ((d + 2) <c^2>^2) - 1, zero for a Gaussian.
    d.T_tr          = scaled.T_ref * c2 / dim;
    d.a2            = c4 / ((dim + 2.0) / dim * c2 * c2) - 1.0;
    d.L1_stationary = l1s;
    // P' dv = P dV: the integrals above are already physical averages times m0.
    d.energy_balance    = energy / m0;
    d.energy_scale      = energy_scale / m0;
    d.L2_stationary     = std::sqrt(l2s);
    const double nan    = std::numeric_limits<double>::quiet_NaN();
    d.L1_exact          = exact_transient ? l1e : nan;
    d.L2_exact          = exact_transient ? std::sqrt(l2e) : nan;
    d.L2_exact_relative = exact_transient ? std::sqrt(l2e / norm_exact) : nan;
    return d;
  }

  namespace
  {
    /// P = w h in physical units, as a VTU field.
    template <int dim> class DensityPostprocessor : public DataPostprocessorScalar<dim>
    {
    public:
      DensityPostprocessor(std::function<double(const Point<dim> &)> weight_function,
                           double                                    density_scale)
          : DataPostprocessorScalar<dim>("P", update_values | update_quadrature_points),
            weight(std::move(weight_function)), scale(density_scale)
      {
      }
      void
      evaluate_scalar_field(const DataPostprocessorInputs::Scalar<dim> &in,
                            std::vector<Vector<double>> &out) const override
      {
        for (unsigned int q = 0; q < in.solution_values.size(); ++q)
          out[q](0) = weight(in.evaluation_points[q]) * in.solution_values[q] * scale;
      }

    private:
      std::function<double(const Point<dim> &)> weight;
      double                                    scale;
    };
  } // namespace

  template <int dim>
  void
  FokkerPlanckProblem<dim>::write_vtu(const Vector<double> &h,
                                      const std::string    &filename) const
  {
    DensityPostprocessor<dim> post([this](const Point<dim> &v) { return weight(v); },
                                   1.0 / Utilities::fixed_power<dim>(scaled.velocity));
    DataOut<dim>              data_out;
    data_out.attach_dof_handler(dof_handler);
    data_out.add_data_vector(h, "unknown");
    data_out.add_data_vector(h, post);
    data_out.build_patches(fe.degree);
    std::ofstream out(filename);
    data_out.write_vtu(out);
  }

  // The members this file defines, for d = 2.
  template double
  FokkerPlanckProblem<2>::l2_distance(
      const Vector<double>                          &h,
      const std::function<double(const Point<2> &)> &density) const;
  template double
  FokkerPlanckProblem<2>::density(const Vector<double> &h, const Vec<2> &V) const;
  template std::pair<Vec<2>, double>
  FokkerPlanckProblem<2>::exact_gaussian(const double t) const;
  template double
  FokkerPlanckProblem<2>::exact_transient_l1_bound(const double t) const;
  template std::pair<double, Vec<2>>
  FokkerPlanckProblem<2>::mass_and_mean(const Vector<double> &h) const;
  template Diagnostics
  FokkerPlanckProblem<2>::diagnostics(const Vector<double> &h, const double t) const;
  template void
  FokkerPlanckProblem<2>::write_vtu(const Vector<double> &h,
                                    const std::string    &filename) const;
  template double
  FokkerPlanckProblem<3>::l2_distance(
      const Vector<double>                          &h,
      const std::function<double(const Point<3> &)> &density) const;
  template double
  FokkerPlanckProblem<3>::density(const Vector<double> &h, const Vec<3> &V) const;
  template std::pair<Vec<3>, double>
  FokkerPlanckProblem<3>::exact_gaussian(const double t) const;
  template double
  FokkerPlanckProblem<3>::exact_transient_l1_bound(const double t) const;
  template std::pair<double, Vec<3>>
  FokkerPlanckProblem<3>::mass_and_mean(const Vector<double> &h) const;
  template Diagnostics
  FokkerPlanckProblem<3>::diagnostics(const Vector<double> &h, const double t) const;
  template void
  FokkerPlanckProblem<3>::write_vtu(const Vector<double> &h,
                                    const std::string    &filename) const;
} // namespace granbath
