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

  double
  FokkerPlanckProblem::l2_distance(
      const Vector<double>                          &h,
      const std::function<double(const Point<2> &)> &density) const
  {
    const QGauss<2> quadrature(fe.degree + 3);
    FEValues<2>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    std::vector<double> values(quadrature.size());
    double              sum = 0;
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      fe_values.get_function_values(h, values);
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const Point<2> &v    = fe_values.quadrature_point(q);
        const double    diff = weight(v) * values[q] - density(v);
        sum += diff * diff * fe_values.JxW(q);
      }
    }
    return std::sqrt(sum);
  }

  double
  FokkerPlanckProblem::density(const Vector<double> &h, const Vec2 &V) const
  {
    return DensityEvaluator(*this, h)(V);
  }

  std::pair<Vec2, double>
  FokkerPlanckProblem::exact_gaussian(const double t) const
  {
    // Exact OU transient in scaled units (a = -(v - mu), B = 1).
    Vec2   exact_mean{{0, 0}};
    double exact_variance = 1;
    if (exact_transient)
    {
      const double decay = std::exp(-t);
      for (unsigned int i = 0; i < 2; ++i)
        exact_mean[i] =
            reference_mean[i] +
            (scene.initial.mean[i] / scaled.velocity - reference_mean[i]) * decay;
      exact_variance =
          1 + (scene.initial.temperature / scaled.T_ref - 1) * decay * decay;
    }
    return {exact_mean, exact_variance};
  }

  double
  FokkerPlanckProblem::exact_transient_l1_bound(const double t) const
  {
    if (!exact_transient)
      return std::numeric_limits<double>::infinity();
    // KL(N(mu, s^2 I) || N(mu_st, I)) in 2D: s^2 - 1 - ln s^2 + |mu - mu_st|^2 / 2,
    // and ||p - q||_1 <= sqrt(2 KL).
    const auto [mean, variance] = exact_gaussian(t);
    const double dx = mean[0] - reference_mean[0], dy = mean[1] - reference_mean[1];
    // x - ln(1 + x) by its series where the difference would cancel.
    const double x  = variance - 1;
    const double kl = (std::abs(x) < 1e-4 ? x * x * (0.5 - x / 3) : x - std::log1p(x)) +
                      (dx * dx + dy * dy) / 2;
    return std::sqrt(2 * std::max(kl, 0.0));
  }

  std::pair<double, Vec2>
  FokkerPlanckProblem::mass_and_mean(const Vector<double> &h) const
  {
    const QGauss<2> quadrature(fe.degree + 3);
    FEValues<2>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    std::vector<double> values(quadrature.size());
    double              m0 = 0;
    Vec2                m1{{0, 0}};
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      fe_values.get_function_values(h, values);
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const Point<2> &v = fe_values.quadrature_point(q);
        const double    P = weight(v) * values[q] * fe_values.JxW(q);
        m0 += P;
        m1[0] += v[0] * P;
        m1[1] += v[1] * P;
      }
    }
    return {m0, Vec2{{m1[0] / m0, m1[1] / m0}}};
  }

  Diagnostics
  FokkerPlanckProblem::diagnostics(const Vector<double> &h, const double t) const
  {
    const QGauss<2> quadrature(fe.degree + 3);
    FEValues<2>     fe_values(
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
    // Outer shell: beyond 80% of the half width along some axis.
    const auto in_shell = [this](const Point<2> &v)
    {
      for (unsigned int k = 0; k < 2; ++k)
      {
        const double mid  = 0.5 * (box[k][0] + box[k][1]);
        const double half = 0.5 * (box[k][1] - box[k][0]);
        if (std::abs(v[k] - mid) > 0.8 * half)
          return true;
      }
      return false;
    };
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
                         const Point<2> &v = fe_values.quadrature_point(q);
                         const Vec2 V{{v[0] * scaled.velocity, v[1] * scaled.velocity}};
                         double     rate = 0, magnitude = 0;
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
        const Point<2> &v  = fe_values.quadrature_point(q);
        const double    P  = weight(v) * values[q];
        const double    dx = fe_values.JxW(q);
        const double    r2 =
            (v[0] - mean[0]) * (v[0] - mean[0]) + (v[1] - mean[1]) * (v[1] - mean[1]);
        c2 += r2 * P * dx;
        c4 += r2 * r2 * P * dx;
        if (in_shell(v))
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
        const double G = gaussian(v, reference_mean, 1.0);
        l1s += std::abs(P - G) * dx;
        l2s += (P - G) * (P - G) * dx;
        if (exact_transient)
        {
          const double E = gaussian(v, exact_mean, exact_variance);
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
    d.mass          = mass_functional * h;
    d.mean_velocity = {{mean[0] * scaled.velocity, mean[1] * scaled.velocity}};
    d.T_tr          = scaled.T_ref * c2 / 2.0;
    d.a2            = c4 / (2.0 * c2 * c2) - 1.0;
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
    class DensityPostprocessor : public DataPostprocessorScalar<2>
    {
    public:
      DensityPostprocessor(std::function<double(const Point<2> &)> weight_function,
                           double                                  density_scale)
          : DataPostprocessorScalar<2>("P", update_values | update_quadrature_points),
            weight(std::move(weight_function)), scale(density_scale)
      {
      }
      void
      evaluate_scalar_field(const DataPostprocessorInputs::Scalar<2> &in,
                            std::vector<Vector<double>> &out) const override
      {
        for (unsigned int q = 0; q < in.solution_values.size(); ++q)
          out[q](0) = weight(in.evaluation_points[q]) * in.solution_values[q] * scale;
      }

    private:
      std::function<double(const Point<2> &)> weight;
      double                                  scale;
    };
  } // namespace

  void
  FokkerPlanckProblem::write_vtu(const Vector<double> &h,
                                 const std::string    &filename) const
  {
    DensityPostprocessor post([this](const Point<2> &v) { return weight(v); },
                              1.0 / (scaled.velocity * scaled.velocity));
    DataOut<2>           data_out;
    data_out.attach_dof_handler(dof_handler);
    data_out.add_data_vector(h, "unknown");
    data_out.add_data_vector(h, post);
    data_out.build_patches(fe.degree);
    std::ofstream out(filename);
    data_out.write_vtu(out);
  }
} // namespace granbath
