// FokkerPlanckProblem: the unknown's weight (the Gaussian ratio's, the zero-flux radial
// profile) and the automatic domain's tail radius.
#include <solver/fokker_planck.h>
#include <solver/fokker_planck_parts.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/mapping_q1.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    template <int dim> using Density = std::function<double(const Point<dim> &)>;

    template <int dim>
    Density<dim>
    gaussian_density(const Vec<dim> &mean, const double variance)
    {
      return [mean, variance](const Point<dim> &v)
      { return gaussian<dim>(v, mean, variance); };
    }

    /// The mean of a covered state (mean_1, ..., mean_d, width).
    template <int dim>
    Vec<dim>
    mean_of(const std::array<double, dim + 1> &state)
    {
      Vec<dim> mean;
      for (unsigned int d = 0; d < dim; ++d)
        mean[d] = state[d];
      return mean;
    }

    /// The 2d unit vectors along the axes: +e_1, -e_1, +e_2, -e_2, ...
    template <int dim>
    std::vector<Vec<dim>>
    axis_directions()
    {
      std::vector<Vec<dim>> directions;
      for (unsigned int d = 0; d < dim; ++d)
        for (const double sign : {1.0, -1.0})
        {
          Vec<dim> e{};
          e[d] = sign;
          directions.push_back(e);
        }
      return directions;
    }

    /// s^(d-1): the radial measure of d-space without the sphere's area.
    template <int dim>
    double
    radial_measure(const double s)
    {
      return dim == 2 ? s : s * s;
    }

    /// The area of the unit sphere in d-space: 2 pi, 4 pi.
    template <int dim>
    constexpr double
    unit_sphere_area()
    {
      return dim == 2 ? 2 * M_PI : 4 * M_PI;
    }

    /// Whether p/w stays at most 1e6 on the mesh \p vertices: the ratio
    /// unknowns give way where the start's density exceeds it.
    template <int dim>
    bool
    ratio_bounded(const std::vector<Point<dim>> &vertices,
                  const Density<dim>            &p,
                  const Density<dim>            &w)
    {
      double r = -1e300;
      for (const auto &v : vertices)
        r = std::max(
            r, std::log(std::max(p(v), 1e-300)) - std::log(std::max(w(v), 1e-300)));
      return r <= std::log(1e6);
    }

    /// The scaled density below which a stage's start P is not looked at by
    /// the ratio test: below the integrator's absolute tolerance on P
    /// (min_absolute_tolerance, solver/time_integrator.h) it is a value the
    /// error test does not resolve. A stage solved on the density unknown
    /// leaves such a tail on its graded cells (the start of the last stage
    /// of fuzz-long draw 20: 5.5e-22 at the corners, 1e7 times the
    /// stationary profile there), which would keep every later stage off the
    /// profile ratio and on the density's undershoot (docs/stability.md).
    constexpr double unresolved_start_density = 1e-12;

    /// ratio_bounded for a mesh stage starting from the measured \p p: its
    /// part above unresolved_start_density, and the Gaussians of the
    /// \p covered states (mean, thermal speed) its design was made for, which
    /// stand for the start's tails below it.
    template <int dim>
    bool
    stage_ratio_bounded(const std::vector<Point<dim>>                  &vertices,
                        const Density<dim>                             &p,
                        const std::vector<std::array<double, dim + 1>> &covered,
                        const Density<dim>                             &w)
    {
      const Density<dim> resolved = [&p](const Point<dim> &v)
      {
        const double value = p(v);
        return value > unresolved_start_density ? value : 0.0;
      };
      bool bounded = ratio_bounded<dim>(vertices, resolved, w);
      for (const auto &c : covered)
      {
        Vec<dim> mean;
        for (unsigned int d = 0; d < dim; ++d)
          mean[d] = c[d];
        bounded =
            bounded && ratio_bounded<dim>(
                           vertices, gaussian_density<dim>(mean, c[dim] * c[dim]), w);
      }
      return bounded;
    }
  } // namespace

  const char *
  weight_choice_word(const WeightChoice c)
  {
    switch (c)
    {
    case WeightChoice::stationary:
      return "stationary";
    case WeightChoice::own:
      return "own";
    case WeightChoice::profile:
      return "profile";
    case WeightChoice::density:
      return "density";
    case WeightChoice::none:
      break;
    }
    return "";
  }

  WeightChoice
  parse_weight_choice(const std::string &word)
  {
    for (const auto c : {WeightChoice::none,
                         WeightChoice::stationary,
                         WeightChoice::own,
                         WeightChoice::profile,
                         WeightChoice::density})
      if (word == weight_choice_word(c))
        return c;
    AssertThrow(false,
                ExcMessage("the checkpoint names the stage weight '" + word +
                           "', which is none of stationary, own, profile, density; "
                           "run the scene afresh"));
    return WeightChoice::none;
  }

  template <int dim>
  std::function<double(const Point<dim> &)>
  FokkerPlanckProblem<dim>::start_density() const
  {
    if (design && design->start_density)
      return design->start_density;
    if (design)
      return [start = design->start](const Point<dim> &v)
      { return gaussian<dim>(v, mean_of<dim>(start), start[dim]); };
    return initial_density();
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::choose_weight()
  {
    // A designed stage built again (resumed, replayed) takes its first
    // choice of weight (MeshDesign::weight); none: choose.
    const WeightChoice given = design ? design->weight : WeightChoice::none;
    if (unknown == Unknown::profile_ratio)
      choose_profile_weight(given);
    if (unknown == Unknown::gaussian_ratio && scene.starts_from_initial_condition)
      choose_gaussian_weight(given);
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::choose_profile_weight(const WeightChoice given)
  {
    double s_max = 0;
    for (unsigned int corner = 0; corner < (1u << dim); ++corner)
    {
      Point<dim> v;
      for (unsigned int d = 0; d < dim; ++d)
        v[d] = box[d][(corner >> d) & 1u];
      s_max = std::max(s_max, distance<dim>(v, reference_mean));
    }
    make_profile_weight(1.01 * s_max);
    // A start far from the stationary state makes P0/w grow by many
    // decades, as for the Gaussian ratio; 'auto' then takes the density
    // (docs/theory.md, "The unknown"). A designed stage looks at the P it
    // starts from where it is known, and a rebuild takes the recorded
    // choice (MeshDesign).
    if (!scene.starts_from_initial_condition ||
        scene.unknown != FeSettings::UnknownChoice::automatic)
      return;
    // A stage starting from a measured P looks at its resolved part and at
    // the Gaussians of its design (stage_ratio_bounded).
    const auto bounded = [this]
    {
      const Density<dim> w        = [this](const Point<dim> &v) { return weight(v); };
      const auto        &vertices = triangulation.get_vertices();
      if (design && design->start_density)
        return stage_ratio_bounded<dim>(
            vertices, design->start_density, covered_states(), w);
      return ratio_bounded<dim>(vertices, start_density(), w);
    };
    const bool to_density =
        given == WeightChoice::none ? !bounded() : given == WeightChoice::density;
    if (to_density)
      unknown = Unknown::density;
    chosen_weight = to_density ? WeightChoice::density : WeightChoice::profile;
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::choose_gaussian_weight(const WeightChoice given)
  {
    // The Gaussian ratio (auto with Gaussian tails: Ornstein-Uhlenbeck,
    // boltzmann) makes the discrete equilibrium exact, but an initial
    // condition hotter (or further off-centre) than the stationary state makes
    // h = P0/G grow by many decades towards the boundary, which ruins the
    // conditioning of the stage systems. Keep the stationary weight only while
    // P0/G stays below 1e6 on the mesh vertices; otherwise the run's own
    // weight, and failing that (auto) the density. The choice depends on the
    // mesh vertices and the design only, so an error estimate's second solve
    // (one degree higher on the same mesh, 'gaussian-ratio') makes the same
    // one.
    const bool stationary =
        given == WeightChoice::none
            ? ratio_bounded<dim>(triangulation.get_vertices(),
                                 start_density(),
                                 gaussian_density<dim>(reference_mean, 1.0))
            : given == WeightChoice::stationary;
    chosen_weight = WeightChoice::stationary;
    if (stationary)
      return;
    if (scene.unknown == FeSettings::UnknownChoice::automatic ||
        given == WeightChoice::density)
    {
      unknown       = Unknown::density;
      chosen_weight = WeightChoice::density;
    }
    // The states of P itself (not the effects' covered distributions, such
    // as a gas the mesh must reach); a function start is not one.
    if ((design || scene.initial.type == InitialConditionSettings::Type::gaussian) &&
        given != WeightChoice::density)
      choose_own_gaussian_weight(given);
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::choose_own_gaussian_weight(const WeightChoice given)
  {
    // A start far from the stationary state: a Gaussian weight of the run's
    // own (a mesh stage's, or the static mesh's), centred between the
    // distributions the mesh covers (the stationary state and the start, or
    // a stage's two ends) and a quarter wider than the widest, keeps P/w
    // bounded on the mesh at both ends (both checked, and the start's known
    // density too), so the tail cells hold a slowly varying h instead of a
    // Gaussian tail that they undershoot (docs/stability.md, "Positivity far
    // from the stationary state").
    const auto covered = covered_states();
    Vec<dim>   lo, hi, mean;
    lo.fill(1e300);
    hi.fill(-1e300);
    double widest = 0;
    for (const auto &c : covered)
    {
      for (unsigned int d = 0; d < dim; ++d)
      {
        lo[d] = std::min(lo[d], c[d]);
        hi[d] = std::max(hi[d], c[d]);
      }
      widest = std::max(widest, c[dim] * c[dim]);
    }
    for (unsigned int d = 0; d < dim; ++d)
      mean[d] = (lo[d] + hi[d]) / 2;
    const double variance = 1.25 * widest;
    const auto   own      = gaussian_density<dim>(mean, variance);
    bool         bounded  = given == WeightChoice::own;
    if (given == WeightChoice::none)
    {
      const auto &vertices = triangulation.get_vertices();
      bounded              = !design || !design->start_density ||
                ratio_bounded<dim>(vertices, design->start_density, own);
      for (const auto &c : covered)
        bounded =
            bounded &&
            ratio_bounded<dim>(
                vertices, gaussian_density<dim>(mean_of<dim>(c), c[dim] * c[dim]), own);
    }
    if (bounded)
    {
      unknown         = Unknown::gaussian_ratio;
      weight_mean     = mean;
      weight_variance = variance;
      chosen_weight   = WeightChoice::own;
    }
  }

  template <int dim>
  double
  FokkerPlanckProblem<dim>::tail_radius(const double tolerance) const
  {
    // Along a ray v = mean + s e the zero radial flux of J = A P - B grad P
    // reads (A.e) P = (e.B e) dP/ds for a radial P, so
    //   ln P(s) = int_0^s (A.e)/(e.B e) ds'.
    // That is the exact stationary state of isotropic operators (the KM-2 gas
    // at u = 0, with or without the bath); otherwise an estimate, which is all a
    // domain size needs (the boundary diagnostic checks the result). The fourth
    // moment beyond s is int_s^inf s'^(d+3) P ds' (the measure s^(d-1) ds times
    // s^4); past the last grid point it is extrapolated from the local power
    // law.
    const double       s_min = 1e-3, s_max = max_tail_radius;
    const unsigned int n = 4000;

    std::vector<double> s(n + 1);
    s[0] = 0;
    for (unsigned int i = 1; i <= n; ++i)
      s[i] = s_min * std::pow(s_max / s_min, (i - 1.0) / (n - 1.0));

    double radius = 0;
    for (const Vec<dim> &e : axis_directions<dim>())
    {
      const std::vector<double> g = zero_flux_slopes(e, s);
      std::vector<double>       log_f(n + 1);
      // log of f = s^(d+3) P, trapezoid for ln P; f(0) = 0.
      double log_P = 0, log_f_max = -1e300;
      log_f[0] = -1e300;
      for (unsigned int i = 1; i <= n; ++i)
      {
        log_P += 0.5 * (g[i] + g[i - 1]) * (s[i] - s[i - 1]);
        log_f[i]  = (dim + 3) * std::log(s[i]) + log_P;
        log_f_max = std::max(log_f_max, log_f[i]);
      }
      // Beyond s_max: f ~ s^q with q = d + 3 + s g; finite only for q < -1.
      const double q = dim + 3 + s[n] * g[n];
      if (!(q < -1))
        return max_tail_radius;           // the fourth moment diverges: cap
      std::vector<double> outside(n + 1); // int_{s_i}^inf f / f_max
      outside[n] = std::exp(log_f[n] - log_f_max) * s[n] / (-1 - q);
      for (unsigned int i = n; i-- > 0;)
        outside[i] = outside[i + 1] + 0.5 *
                                          (std::exp(log_f[i] - log_f_max) +
                                           std::exp(log_f[i + 1] - log_f_max)) *
                                          (s[i + 1] - s[i]);
      unsigned int i = 0;
      while (i < n && outside[i] > tolerance * outside[0])
        ++i;
      radius = std::max(radius, s[i]);
    }
    return radius;
  }

  template <int dim>
  std::vector<double>
  FokkerPlanckProblem<dim>::zero_flux_slopes(const Vec<dim>            &e,
                                             const std::vector<double> &s) const
  {
    const double drift_factor     = scaled.time / scaled.velocity;
    const double diffusion_factor = scaled.time / (scaled.velocity * scaled.velocity);
    const std::size_t     n       = s.size();
    std::vector<Vec<dim>> velocities(n);
    for (std::size_t i = 0; i < n; ++i)
      for (unsigned int d = 0; d < dim; ++d)
        velocities[i][d] = (reference_mean[d] + s[i] * e[d]) * scaled.velocity;
    FluxCoefficients<dim> c;
    c.reset(n);
    for (const auto &effect : effects)
      effect->add_flux_coefficients(velocities, c);
    std::vector<double> g(n);
    for (std::size_t i = 0; i < n; ++i)
    {
      double a = 0, b = 0;
      for (unsigned int k = 0; k < dim; ++k)
      {
        a += drift_factor * c.drift[i][k] * e[k];
        for (unsigned int l = 0; l < dim; ++l)
          b += diffusion_factor * e[k] * c.diffusion[i][k][l] * e[l];
      }
      AssertThrow(b > 0,
                  ExcMessage("the zero-flux radial profile (automatic domain sizing "
                             "for heavy tails, Discretization/Unknown = "
                             "profile-ratio) needs a diffusion along every ray, and "
                             "the active effects have none at |v| = " +
                             std::to_string(s[i]) +
                             " thermal speeds. Set Mesh/Domain half width and "
                             "Discretization/Unknown = density."));
      g[i] = a / b;
    }
    return g;
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::make_profile_weight(const double s_max)
  {
    // ln w(s) = int_0^s g, g the slope of the zero-flux radial profile
    // (tail_radius) averaged over the 2d axis rays (equal for an isotropic
    // operator), linear between the nodes of the grid s_i = s_0 sinh(i d)
    // (steps of 0.07% of s beyond s_0 on the M = 2 domain of 1333 thermal
    // speeds: the core and the far tail alike): ln w is then piecewise
    // quadratic with exactly that slope, so that P = w h and the drift
    // A - B grad ln w of the h equation are consistent. Normalised to a
    // probability density in velocity space.
    const unsigned int n = profile_nodes;
    profile_step         = std::asinh(s_max / profile_scale) / n;
    profile_s.resize(n + 1);
    for (unsigned int i = 0; i <= n; ++i)
      profile_s[i] = profile_scale * std::sinh(i * profile_step);
    const std::vector<double> &s = profile_s;
    profile_slope.assign(n + 1, 0.0);
    const auto directions = axis_directions<dim>();
    for (const Vec<dim> &e : directions)
    {
      const std::vector<double> g = zero_flux_slopes(e, s);
      for (unsigned int i = 0; i <= n; ++i)
        profile_slope[i] += 1.0 / directions.size() * g[i];
    }
    profile_log.assign(n + 1, 0.0);
    for (unsigned int i = 1; i <= n; ++i)
      profile_log[i] =
          profile_log[i - 1] +
          0.5 * (profile_slope[i - 1] + profile_slope[i]) * (s[i] - s[i - 1]);
    // Normalisation: int |S^(d-1)| s^(d-1) w(s) ds, Simpson on each interval of the
    // grid (ln w is quadratic there); the peak is at s = 0 (g <= 0), so no overflow.
    double z = 0;
    for (unsigned int i = 0; i < n; ++i)
    {
      const double sm = 0.5 * (s[i] + s[i + 1]);
      z += (s[i + 1] - s[i]) / 6 *
           (radial_measure<dim>(s[i]) * std::exp(profile_log[i]) +
            4 * radial_measure<dim>(sm) * std::exp(profile_log_weight(sm)) +
            radial_measure<dim>(s[i + 1]) * std::exp(profile_log[i + 1]));
    }
    const double log_z = std::log(unit_sphere_area<dim>() * z);
    for (auto &l : profile_log)
      l -= log_z;
    weight_mean = reference_mean;
  }

  template <int dim>
  double
  FokkerPlanckProblem<dim>::profile_log_weight(const double s, double *slope) const
  {
    const std::size_t n = profile_log.size() - 1;
    std::size_t       i = std::min<std::size_t>(
        n - 1, static_cast<std::size_t>(std::asinh(s / profile_scale) / profile_step));
    // asinh's rounding may land one node off
    while (i > 0 && s < profile_s[i])
      --i;
    while (i + 1 < n && s >= profile_s[i + 1])
      ++i;
    const double t = s - profile_s[i];
    const double dg =
        (profile_slope[i + 1] - profile_slope[i]) / (profile_s[i + 1] - profile_s[i]);
    if (slope != nullptr)
      *slope = profile_slope[i] + dg * t;
    return profile_log[i] + profile_slope[i] * t + 0.5 * dg * t * t;
  }

  template <int dim>
  std::string
  FokkerPlanckProblem<dim>::unknown_description() const
  {
    if (unknown == Unknown::density)
      return "density";
    if (unknown == Unknown::profile_ratio)
      return "profile-ratio";
    if (weight_variance == 1.0 && weight_mean == reference_mean)
      return "gaussian-ratio";
    std::ostringstream out;
    out << std::setprecision(4) << "gaussian-ratio (own weight: width "
        << std::sqrt(weight_variance) << " at ";
    for (unsigned int d = 0; d < dim; ++d)
      out << (d > 0 ? ", " : "") << weight_mean[d];
    out << ")";
    return out.str();
  }

  template <int dim>
  double
  FokkerPlanckProblem<dim>::weight(const Point<dim> &v) const
  {
    if (unknown == Unknown::profile_ratio)
      return std::exp(profile_log_weight(distance<dim>(v, weight_mean)));
    return unknown == Unknown::gaussian_ratio
               ? gaussian<dim>(v, weight_mean, weight_variance)
               : 1.0;
  }

  template <int dim>
  Vector<double>
  FokkerPlanckProblem<dim>::dof_weights() const
  {
    std::vector<Point<dim>> points(dof_handler.n_dofs());
    DoFTools::map_dofs_to_support_points(MappingQ1<dim>(), dof_handler, points);
    Vector<double> w(dof_handler.n_dofs());
    for (unsigned int i = 0; i < points.size(); ++i)
      w(i) = std::max(weight(points[i]), 1e-280);
    return w;
  }

  // The members this file defines, for d = 2.
  template std::function<double(const Point<2> &)>
  FokkerPlanckProblem<2>::start_density() const;
  template void
  FokkerPlanckProblem<2>::choose_weight();
  template void
  FokkerPlanckProblem<2>::choose_profile_weight(const WeightChoice given);
  template void
  FokkerPlanckProblem<2>::choose_gaussian_weight(const WeightChoice given);
  template void
  FokkerPlanckProblem<2>::choose_own_gaussian_weight(const WeightChoice given);
  template double
  FokkerPlanckProblem<2>::tail_radius(const double tolerance) const;
  template std::vector<double>
  FokkerPlanckProblem<2>::zero_flux_slopes(const Vec<2>              &e,
                                           const std::vector<double> &s) const;
  template void
  FokkerPlanckProblem<2>::make_profile_weight(const double s_max);
  template double
  FokkerPlanckProblem<2>::profile_log_weight(const double s, double *slope) const;
  template std::string
  FokkerPlanckProblem<2>::unknown_description() const;
  template double
  FokkerPlanckProblem<2>::weight(const Point<2> &v) const;
  template Vector<double>
  FokkerPlanckProblem<2>::dof_weights() const;
  template std::function<double(const Point<3> &)>
  FokkerPlanckProblem<3>::start_density() const;
  template void
  FokkerPlanckProblem<3>::choose_weight();
  template void
  FokkerPlanckProblem<3>::choose_profile_weight(const WeightChoice given);
  template void
  FokkerPlanckProblem<3>::choose_gaussian_weight(const WeightChoice given);
  template void
  FokkerPlanckProblem<3>::choose_own_gaussian_weight(const WeightChoice given);
  template double
  FokkerPlanckProblem<3>::tail_radius(const double tolerance) const;
  template std::vector<double>
  FokkerPlanckProblem<3>::zero_flux_slopes(const Vec<3>              &e,
                                           const std::vector<double> &s) const;
  template void
  FokkerPlanckProblem<3>::make_profile_weight(const double s_max);
  template double
  FokkerPlanckProblem<3>::profile_log_weight(const double s, double *slope) const;
  template std::string
  FokkerPlanckProblem<3>::unknown_description() const;
  template double
  FokkerPlanckProblem<3>::weight(const Point<3> &v) const;
  template Vector<double>
  FokkerPlanckProblem<3>::dof_weights() const;
} // namespace granbath
