#include "fokker_planck.h"

#include <fe/sparse_cholesky.h>

#include <fe/effect_registry.h>
#include <fe/jump_assembly.h>
#include <fe/positive_projection.h>
#include <fe/velocity_mesh.h>
#include <kernels/stopwatch.h>
#include <kernels/text.h>

#include <deal.II/base/function_parser.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q1.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/data_postprocessor.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// Isotropic Gaussian density in scaled units.
    double
    gaussian(const Point<2> &v, const Vec2 &mean, const double variance)
    {
      const double dx = v[0] - mean[0], dy = v[1] - mean[1];
      return std::exp(-(dx * dx + dy * dy) / (2 * variance)) / (2 * M_PI * variance);
    }
  } // namespace

  namespace
  {
    /// The scene's active effects, in registry order, each reading its own
    /// subsection Effects/<subsection> of the scene's parameters.
    std::vector<std::unique_ptr<Effect>>
    make_scene_effects(const FeSettings &scene)
    {
      const kernels::GasState              gas = scene.gas_state();
      const EffectContext                  context{scene.physics, gas};
      std::vector<std::unique_ptr<Effect>> effects;
      for (const auto &name : scene.active_effects())
        for (const auto &entry : effect_registry())
          if (entry.name == name)
          {
            if (scene.parameters != nullptr)
            {
              scene.parameters->enter_subsection("Effects");
              if (!entry.subsection.empty())
                scene.parameters->enter_subsection(entry.subsection);
            }
            // Without a parsed handler (scenes built in code) the effect
            // reads its declared defaults.
            ParameterHandler dummy;
            entry.declare_parameters(dummy);
            effects.push_back(
                entry.create(context, scene.parameters ? *scene.parameters : dummy));
            if (scene.parameters != nullptr)
            {
              if (!entry.subsection.empty())
                scene.parameters->leave_subsection();
              scene.parameters->leave_subsection();
            }
          }
      return effects;
    }
  } // namespace

  std::shared_ptr<Function<2>>
  parse_initial_function(const InitialConditionSettings &ic)
  {
    auto                          parsed = std::make_shared<FunctionParser<2>>(1);
    std::map<std::string, double> constants;
    for (const auto &c : Utilities::split_string_list(ic.constants, ','))
    {
      const auto kv = Utilities::split_string_list(c, '=');
      bool       ok = kv.size() == 2 && !kv[0].empty();
      if (ok)
        try
        {
          constants[kv[0]] = Utilities::string_to_double(kv[1]);
        }
        catch (...)
        {
          ok = false;
        }
      AssertThrow(ok,
                  ExcMessage("Initial condition/Function constants: '" + c +
                             "' is not of the form name=number, e.g. 'a=1, b=2'"));
    }
    // deal.II prints muparser's own five-line report on std::cerr before it
    // throws: keep it off the terminal and report its short reason in one line.
    std::ostringstream swallowed;
    std::streambuf    *cerr_buffer = std::cerr.rdbuf(swallowed.rdbuf());
    std::string        reason;
    try
    {
      parsed->initialize("vx,vy", ic.expression, constants);
      // deal.II 9.4 parses on the first evaluation: force it here.
      (void)parsed->value(Point<2>());
    }
    catch (const ExceptionBase &e)
    {
      std::ostringstream info;
      e.print_info(info);
      reason = info.str();
    }
    catch (const std::exception &e)
    {
      reason = e.what();
    }
    std::cerr.rdbuf(cerr_buffer);
    if (reason.empty() && parsed->n_components != 1)
      reason = "not one expression";
    if (!reason.empty())
    {
      // fold deal.II's indentation and line breaks
      std::string folded = collapse_blanks(reason);
      // deal.II's "Parsing Error at Column N" gives muparser's error code as
      // N: keep muparser's own reason only.
      const std::string said = "The parser said: ";
      if (const auto at = folded.find(said); at != std::string::npos)
        folded = "muparser: " + folded.substr(at + said.size());
      AssertThrow(false,
                  ExcMessage("Initial condition/Function expression = '" +
                             ic.expression +
                             "' is not a valid muparser expression of vx, "
                             "vy (" +
                             folded + "); fix its syntax, e.g. 'exp(-(vx^2+vy^2))'"));
    }
    return parsed;
  }

  namespace
  {
    /// The union of the effects' properties (see FokkerPlanckProblem::properties()).
    EffectProperties
    combine(const std::vector<std::unique_ptr<Effect>> &effects)
    {
      EffectProperties all;
      all.ornstein_uhlenbeck = !effects.empty();
      all.gaussian_tails     = !effects.empty();
      for (const auto &e : effects)
      {
        const EffectProperties p = e->properties();
        all.ornstein_uhlenbeck   = all.ornstein_uhlenbeck && p.ornstein_uhlenbeck;
        all.gaussian_tails =
            all.gaussian_tails && (p.ornstein_uhlenbeck || p.gaussian_tails);
        all.has_fluxes      = all.has_fluxes || p.has_fluxes;
        all.has_loss        = all.has_loss || p.has_loss;
        all.has_gain        = all.has_gain || p.has_gain;
        all.has_jump_kernel = all.has_jump_kernel || p.has_jump_kernel;
        if (!p.tail_parameter.empty())
          all.tail_parameter =
              (all.tail_parameter.empty() ? "" : all.tail_parameter + ", ") + "for " +
              e->name() + ", lower " + p.tail_parameter;
        if (p.tail_tolerance > 0)
          all.tail_tolerance = all.tail_tolerance > 0
                                   ? std::min(all.tail_tolerance, p.tail_tolerance)
                                   : p.tail_tolerance;
        all.covered.insert(all.covered.end(), p.covered.begin(), p.covered.end());
      }
      return all;
    }

    /// The unknown asked for; 'auto': the Gaussian ratio where the
    /// stationary state has Gaussian tails (exact for Ornstein-Uhlenbeck
    /// operators, positive to round-off for the full collision operator),
    /// the profile ratio for heavy-tailed fluxes (the Kramers-Moyal power-law
    /// tails: its weight has them), else the density.
    Unknown
    resolve_unknown(const std::string &name, const EffectProperties &properties)
    {
      if (name == "density")
        return Unknown::density;
      if (name == "gaussian-ratio")
        return Unknown::gaussian_ratio;
      if (name == "profile-ratio")
        return Unknown::profile_ratio;
      if (properties.gaussian_tails)
        return Unknown::gaussian_ratio;
      return properties.has_fluxes && properties.tail_tolerance > 0
                 ? Unknown::profile_ratio
                 : Unknown::density;
    }
  } // namespace

  EffectProperties
  scene_effect_properties(const FeSettings &settings)
  {
    return combine(make_scene_effects(settings));
  }

  FokkerPlanckProblem::FokkerPlanckProblem(const FeSettings &settings)
      : FokkerPlanckProblem(settings, make_scene_effects(settings), std::nullopt)
  {
  }

  FokkerPlanckProblem::FokkerPlanckProblem(
      const FeSettings &settings, std::vector<std::unique_ptr<Effect>> effects_)
      : FokkerPlanckProblem(settings, std::move(effects_), std::nullopt)
  {
  }

  FokkerPlanckProblem::FokkerPlanckProblem(const FeSettings &settings,
                                           const MeshDesign &design_)
      : FokkerPlanckProblem(settings, make_scene_effects(settings), design_)
  {
  }

  Unknown
  FokkerPlanckProblem::unknown_on(const FeSettings &settings, const MeshDesign &design)
  {
    return FokkerPlanckProblem(settings, make_scene_effects(settings), design, true)
        .unknown;
  }

  FokkerPlanckProblem::FokkerPlanckProblem(
      const FeSettings                    &settings,
      std::vector<std::unique_ptr<Effect>> effects_,
      std::optional<MeshDesign>            design_,
      const bool                           unknown_only_)
      : scene(settings), gas(settings.gas_state()), theory(settings.reference_theory()),
        effects(std::move(effects_)), combined(combine(effects)),
        design(std::move(design_)), unknown_only(unknown_only_), fe(settings.degree),
        dof_handler(triangulation)
  {
    Assert(!design ||
               (settings.mesh.half_width == 0 && settings.mesh.core_half_width == 0),
           ExcMessage("a mesh design needs the automatic domain and core"));
    unknown         = resolve_unknown(scene.unknown_name, combined);
    scaled.T_ref    = theory.T_tr;
    scaled.M        = scene.physics.intruder_mass;
    scaled.velocity = std::sqrt(theory.T_tr / scaled.M);
    scaled.time     = theory.relaxation_time();
    for (unsigned int d = 0; d < 2; ++d)
      reference_mean[d] = theory.mean_velocity[d] / scaled.velocity;
    weight_mean = reference_mean;

    for (const auto &e : effects)
      names.push_back(e->name());
    exact_transient = combined.ornstein_uhlenbeck && scene.initial.type == "gaussian";

    setup_mesh();
    if (!unknown_only)
      assemble();
  }

  FokkerPlanckProblem::~FokkerPlanckProblem()
  {
    dof_handler.clear();
  }

  TimeSteppingSettings
  FokkerPlanckProblem::time_settings(const TimeSteppingSettings &time) const
  {
    TimeSteppingSettings resolved = time;
    if (resolved.preconditioner == "auto")
      // The exact factorisation of M - gamma K, whose solves (two sweeps of
      // its LU, no refinement) cost less than ILU(0)-GMRES's ~8 iterations:
      // 2.4-3.6x faster on the foundation bench, and ILU(0) stalls on
      // graded Kramers-Moyal far fields (docs/benchmarks.md, "Stage
      // solves"). A jump kernel factorises its near field.
      resolved.preconditioner = combined.has_jump_kernel ? "near-field" : "direct";
    return resolved;
  }

  std::vector<std::array<double, 3>>
  FokkerPlanckProblem::covered_states() const
  {
    if (design)
      return design->covered;
    std::vector<std::array<double, 3>> covered = {
        {{reference_mean[0], reference_mean[1], 1.0}}};
    if (scene.starts_from_initial_condition && scene.initial.type == "gaussian")
      covered.push_back({{scene.initial.mean[0] / scaled.velocity,
                          scene.initial.mean[1] / scaled.velocity,
                          std::sqrt(scene.initial.temperature / scaled.T_ref)}});
    return covered;
  }

  std::vector<std::array<double, 3>>
  FokkerPlanckProblem::covered_distributions() const
  {
    auto covered = covered_states();
    if (design)
      return covered;
    for (const auto &g : combined.covered)
      covered.push_back({{g.mean[0] / scaled.velocity,
                          g.mean[1] / scaled.velocity,
                          std::sqrt(g.temperature / scaled.T_ref)}});
    return covered;
  }

  std::vector<std::string>
  FokkerPlanckProblem::effect_summaries() const
  {
    std::vector<std::string> s;
    for (const auto &e : effects)
      s.push_back(e->summary());
    return s;
  }

  unsigned int
  FokkerPlanckProblem::n_dofs() const
  {
    return dof_handler.n_dofs();
  }

  unsigned int
  FokkerPlanckProblem::n_cells() const
  {
    return triangulation.n_active_cells();
  }

  double
  FokkerPlanckProblem::domain_half_width() const
  {
    double r = 0;
    for (const auto &v : triangulation.get_vertices())
      r = std::max({r, std::abs(v[0]), std::abs(v[1])});
    return r;
  }

  void
  FokkerPlanckProblem::check_memory(const std::array<meshes::AxisLayout, 2> &axes)
  {
    // A jump kernel couples each cell to those within its reach: the mean
    // share of the domain within reach (plus a cell), sampled on a grid.
    double coupled = 0;
    if (combined.has_jump_kernel)
    {
      const double           width  = axes[0].upper - axes[0].lower;
      const double           height = axes[1].upper - axes[1].lower;
      const double           cell = std::hypot(axes[0].cell_width, axes[1].cell_width);
      constexpr unsigned int n_samples = 8;
      for (const auto &e : effects)
        if (const auto *kernel = e->jump_kernel(); kernel != nullptr)
          for (unsigned int i = 0; i < n_samples; ++i)
            for (unsigned int j = 0; j < n_samples; ++j)
            {
              const Vec2 V{
                  {(axes[0].lower + (i + 0.5) / n_samples * width) * scaled.velocity,
                   (axes[1].lower + (j + 0.5) / n_samples * height) * scaled.velocity}};
              const double R = kernel->reach(V) / scaled.velocity + cell;
              coupled += std::min(1.0, M_PI * R * R / (width * height)) /
                         (n_samples * n_samples);
            }
      coupled = std::min(1.0, coupled);
    }
    const auto at_degree = [&](const unsigned int degree)
    {
      return estimate_fe_memory(
          static_cast<double>(meshes::cell_widths(axes[0]).size()),
          static_cast<double>(meshes::cell_widths(axes[1]).size()),
          degree,
          coupled);
    };
    memory = at_degree(scene.degree);
    // The error estimate's second solve (one degree higher on this mesh) is
    // checked now too, before the run spends its time.
    const MemoryEstimate second = scene.estimate_degree > scene.degree
                                      ? at_degree(scene.estimate_degree)
                                      : memory;
    // The run's own need first; the estimate's only when the run fits.
    const bool second_larger = scene.memory_budget > 0 &&
                               memory.bytes <= scene.memory_budget &&
                               second.bytes > memory.bytes;
    const auto       &checked = second_larger ? second : memory;
    const std::string what =
        (design ? design->label : std::string("the FE problem")) +
        (second_larger ? " at Discretization/Element degree = " +
                             std::to_string(scene.estimate_degree) +
                             " (the error estimate's second solve, Accuracy/Error "
                             "estimate)"
                       : std::string());
    AssertThrow(scene.memory_budget <= 0 || checked.bytes <= scene.memory_budget,
                dealii::ExcMessage(
                    what + " would need about " + checked.description() +
                    ", more than the memory budget of " +
                    format_bytes(scene.memory_budget) + " (" +
                    scene.memory_budget_origin +
                    "); lower Mesh/Cells per thermal speed, Discretization/Element "
                    "degree or Mesh/Number of thermal speeds, or raise "
                    "Resources/Memory budget if the machine has the memory"));
  }

  void
  FokkerPlanckProblem::setup_mesh()
  {
    const auto                          &m = scene.mesh;
    std::array<std::array<double, 2>, 2> domain;
    if (m.half_width > 0)
    {
      for (unsigned int d = 0; d < 2; ++d)
        domain[d] = {
            {reference_mean[d] - m.half_width, reference_mean[d] + m.half_width}};
    }
    else
    {
      domain = meshes::covering_box(covered_distributions(), m.n_sigmas);
      // Heavy-tailed effects (power laws): also cover the radius that leaves
      // at most their tolerance of the fourth moment outside; the graded mesh
      // keeps the far region cheap.
      if (combined.tail_tolerance > 0)
      {
        const double radius = tail_radius(combined.tail_tolerance);
        for (unsigned int d = 0; d < 2; ++d)
          domain[d] = {{std::min(domain[d][0], reference_mean[d] - radius),
                        std::max(domain[d][1], reference_mean[d] + radius)}};
      }
    }
    // Uniform core: a fixed half width around the stationary mean if given,
    // else the box covering 'Core thermal speeds' of every distribution above.
    std::array<std::array<double, 2>, 2> core = domain;
    if (m.core_half_width > 0)
      for (unsigned int d = 0; d < 2; ++d)
        core[d] = {{reference_mean[d] - m.core_half_width,
                    reference_mean[d] + m.core_half_width}};
    else if (m.half_width == 0 && m.core_sigmas < m.n_sigmas)
      core = meshes::covering_box(covered_distributions(), m.core_sigmas);
    std::array<meshes::AxisLayout, 2> axes;
    for (unsigned int d = 0; d < 2; ++d)
    {
      axes[d].lower      = domain[d][0];
      axes[d].upper      = domain[d][1];
      axes[d].core_lower = core[d][0];
      axes[d].core_upper = core[d][1];
      // Resolve the narrowest distribution the run carries: a start colder
      // than the stationary state needs proportionally smaller cells.
      // (A designed stage mesh resolves only what it covers: a hot stage
      // gets cells as wide as its own narrowest width.)
      double narrowest = design ? std::numeric_limits<double>::max() : 1.0;
      for (const auto &c : covered_distributions())
        narrowest = std::min(narrowest, c[2]);
      axes[d].cell_width = narrowest / m.cells_per_thermal_speed;
      axes[d].grading    = m.grading;
    }
    check_memory(axes);
    meshes::make_velocity_mesh(triangulation, axes[0], axes[1]);
    dof_handler.distribute_dofs(fe);
    box = domain;

    // The start's density P0 (a mesh stage's Gaussian start, or the scene's
    // initial condition), and whether p/w stays at most 1e6 on the mesh
    // vertices: the ratio unknowns give way where P0/w exceeds it.
    using Density            = std::function<double(const Point<2> &)>;
    const auto start_density = [this]() -> Density
    {
      if (design && design->start_density)
        return design->start_density;
      if (design)
        return [start = design->start](const Point<2> &v) {
          return gaussian(v, Vec2{{start[0], start[1]}}, start[2]);
        };
      return initial_density();
    };
    const auto gaussian_density = [](const Vec2 &mean, const double variance) -> Density
    {
      return [mean, variance](const Point<2> &v)
      { return gaussian(v, mean, variance); };
    };
    const auto &vertices      = triangulation.get_vertices();
    const auto  ratio_bounded = [&vertices](const Density &p, const Density &w)
    {
      double r = -1e300;
      for (const auto &v : vertices)
        r = std::max(
            r, std::log(std::max(p(v), 1e-300)) - std::log(std::max(w(v), 1e-300)));
      return r <= std::log(1e6);
    };

    // A designed stage built again (resumed, replayed) takes its first
    // choice of weight (MeshDesign::weight); empty: choose.
    const std::string given = design ? design->weight : std::string();
    if (unknown == Unknown::profile_ratio)
    {
      double s_max = 0;
      for (const double x : {box[0][0], box[0][1]})
        for (const double y : {box[1][0], box[1][1]})
          s_max =
              std::max(s_max, std::hypot(x - reference_mean[0], y - reference_mean[1]));
      make_profile_weight(1.01 * s_max);
      // A start far from the stationary state makes P0/w grow by many
      // decades, as for the Gaussian ratio below; 'auto' then takes the
      // density (docs/theory.md, "The unknown"). A designed stage looks at
      // the P it starts from where it is known, and a rebuild takes the
      // recorded choice (MeshDesign).
      if (scene.starts_from_initial_condition && scene.unknown_name == "auto")
      {
        const bool to_density = given.empty() ? !ratio_bounded(start_density(),
                                                               [this](const Point<2> &v)
                                                               { return weight(v); })
                                              : given == "density";
        if (to_density)
          unknown = Unknown::density;
        chosen_weight = to_density ? "density" : "profile";
      }
    }

    // The Gaussian ratio (auto with Gaussian tails: Ornstein-Uhlenbeck,
    // boltzmann) makes the discrete equilibrium exact, but an initial
    // condition hotter (or further off-centre) than the stationary state makes
    // h = P0/G grow by many decades towards the boundary, which ruins the
    // conditioning of the stage systems. Keep the stationary weight only while
    // P0/G stays below 1e6 on the mesh vertices; otherwise the run's own
    // weight below, and failing that (auto) the density. The choice depends
    // on the mesh vertices and the design only, so an error estimate's second
    // solve (one degree higher on the same mesh, 'gaussian-ratio') makes the
    // same one.
    if (unknown == Unknown::gaussian_ratio && scene.starts_from_initial_condition)
    {
      const bool stationary =
          given.empty()
              ? ratio_bounded(start_density(), gaussian_density(reference_mean, 1.0))
              : given == "stationary";
      chosen_weight = "stationary";
      if (!stationary)
      {
        if (scene.unknown_name == "auto" || given == "density")
        {
          unknown       = Unknown::density;
          chosen_weight = "density";
        }
        // A start far from the stationary state: a Gaussian weight of the
        // run's own (a mesh stage's, or the static mesh's), centred between
        // the distributions the mesh covers (the stationary state and the
        // start, or a stage's two ends) and a quarter wider than the widest,
        // keeps P/w bounded on the mesh at both ends (both checked, and the
        // start's known density too), so the tail cells hold a slowly
        // varying h instead of a Gaussian tail that they undershoot
        // (docs/stability.md, "Positivity far from the stationary state").
        // The states of P itself (not the effects' covered distributions,
        // such as a gas the mesh must reach); a function start is not one.
        const auto covered = covered_states();
        if ((design || scene.initial.type == "gaussian") && given != "density")
        {
          Vec2   lo{{1e300, 1e300}}, hi{{-1e300, -1e300}};
          double widest = 0;
          for (const auto &c : covered)
          {
            for (unsigned int d = 0; d < 2; ++d)
            {
              lo[d] = std::min(lo[d], c[d]);
              hi[d] = std::max(hi[d], c[d]);
            }
            widest = std::max(widest, c[2] * c[2]);
          }
          const Vec2   mean{{(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2}};
          const double variance = 1.25 * widest;
          const auto   own      = gaussian_density(mean, variance);
          bool         bounded  = given == "own";
          if (given.empty())
          {
            bounded = !design || !design->start_density ||
                      ratio_bounded(design->start_density, own);
            for (const auto &c : covered)
              bounded =
                  bounded &&
                  ratio_bounded(gaussian_density({{c[0], c[1]}}, c[2] * c[2]), own);
          }
          if (bounded)
          {
            unknown         = Unknown::gaussian_ratio;
            weight_mean     = mean;
            weight_variance = variance;
            chosen_weight   = "own";
          }
        }
      }
    }
    // The start's density is the caller's (a previous stage's evaluator):
    // not kept beyond the construction.
    if (design)
      design->start_density = nullptr;

    if (unknown_only)
      return;
    DynamicSparsityPattern dsp(dof_handler.n_dofs());
    DoFTools::make_sparsity_pattern(dof_handler, dsp);
    // A jump kernel couples every cell with those within its reach; the mass
    // matrix shares the pattern, so that M - gamma K needs no second one. The
    // neighbour pattern is kept as the operator's near field, which is what
    // the solvers factorise (NearFieldSolver, fe/discrete_operator.h).
    if (combined.has_jump_kernel)
      near_sparsity.copy_from(dsp);
    for (const auto &e : effects)
      if (e->jump_kernel() != nullptr)
        add_jump_sparsity(dof_handler, *e->jump_kernel(), scaled.velocity, dsp);
    sparsity.copy_from(dsp);
    mass.reinit(sparsity);
    op.reinit(sparsity);
    op.set_near_field(combined.has_jump_kernel ? &near_sparsity : nullptr);
    for (const auto &e : effects)
      for (unsigned int k = 0; k < e->gain_terms().size(); ++k)
      {
        op.low_rank().U.emplace_back(dof_handler.n_dofs());
        op.low_rank().V.emplace_back(dof_handler.n_dofs());
      }
    mass_functional.reinit(dof_handler.n_dofs());
  }

  double
  FokkerPlanckProblem::tail_radius(const double tolerance) const
  {
    // Along a ray v = mean + s e the zero radial flux of J = A P - B grad P
    // reads (A.e) P = (e.B e) dP/ds for a radial P, so
    //   ln P(s) = int_0^s (A.e)/(e.B e) ds'.
    // That is the exact stationary state of isotropic operators (the KM-2 gas
    // at u = 0, with or without the bath); otherwise an estimate, which is all a
    // domain size needs (the boundary diagnostic checks the result). The fourth
    // moment beyond s is int_s^inf s'^5 P ds' (2D measure s ds times s^4); past
    // the last grid point it is extrapolated from the local power law.
    const double       s_min = 1e-3, s_max = max_tail_radius;
    const unsigned int n = 4000;

    std::vector<double> s(n + 1);
    s[0] = 0;
    for (unsigned int i = 1; i <= n; ++i)
      s[i] = s_min * std::pow(s_max / s_min, (i - 1.0) / (n - 1.0));

    double radius = 0;
    for (const Vec2 e : {Vec2{{1, 0}}, Vec2{{-1, 0}}, Vec2{{0, 1}}, Vec2{{0, -1}}})
    {
      const std::vector<double> g = zero_flux_slopes(e, s);
      std::vector<double>       log_f(n + 1);
      // log of f = s^5 P, trapezoid for ln P; f(0) = 0.
      double log_P = 0, log_f_max = -1e300;
      log_f[0] = -1e300;
      for (unsigned int i = 1; i <= n; ++i)
      {
        log_P += 0.5 * (g[i] + g[i - 1]) * (s[i] - s[i - 1]);
        log_f[i]  = 5 * std::log(s[i]) + log_P;
        log_f_max = std::max(log_f_max, log_f[i]);
      }
      // Beyond s_max: f ~ s^q with q = 5 + s g; finite only for q < -1.
      const double q = 5 + s[n] * g[n];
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

  std::vector<double>
  FokkerPlanckProblem::zero_flux_slopes(const Vec2                &e,
                                        const std::vector<double> &s) const
  {
    const double drift_factor     = scaled.time / scaled.velocity;
    const double diffusion_factor = scaled.time / (scaled.velocity * scaled.velocity);
    const std::size_t n           = s.size();
    std::vector<Vec2> velocities(n);
    for (std::size_t i = 0; i < n; ++i)
      for (unsigned int d = 0; d < 2; ++d)
        velocities[i][d] = (reference_mean[d] + s[i] * e[d]) * scaled.velocity;
    FluxCoefficients c;
    c.reset(n);
    for (const auto &effect : effects)
      effect->add_flux_coefficients(velocities, c);
    std::vector<double> g(n);
    for (std::size_t i = 0; i < n; ++i)
    {
      double a = 0, b = 0;
      for (unsigned int k = 0; k < 2; ++k)
      {
        a += drift_factor * c.drift[i][k] * e[k];
        for (unsigned int l = 0; l < 2; ++l)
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

  void
  FokkerPlanckProblem::make_profile_weight(const double s_max)
  {
    // ln w(s) = int_0^s g, g the slope of the zero-flux radial profile
    // (tail_radius) averaged over the four axis rays (equal for an isotropic
    // operator), linear between the nodes of the grid s_i = s_0 sinh(i d)
    // (steps of 0.07% of s beyond s_0 on the M = 2 domain of 1333 thermal
    // speeds: the core and the far tail alike): ln w is then piecewise
    // quadratic with exactly that slope, so that P = w h and the drift
    // A - B grad ln w of the h equation are consistent. Normalised to a
    // probability density on the plane.
    const unsigned int n = profile_nodes;
    profile_step         = std::asinh(s_max / profile_scale) / n;
    profile_s.resize(n + 1);
    for (unsigned int i = 0; i <= n; ++i)
      profile_s[i] = profile_scale * std::sinh(i * profile_step);
    const std::vector<double> &s = profile_s;
    profile_slope.assign(n + 1, 0.0);
    for (const Vec2 e : {Vec2{{1, 0}}, Vec2{{-1, 0}}, Vec2{{0, 1}}, Vec2{{0, -1}}})
    {
      const std::vector<double> g = zero_flux_slopes(e, s);
      for (unsigned int i = 0; i <= n; ++i)
        profile_slope[i] += 0.25 * g[i];
    }
    profile_log.assign(n + 1, 0.0);
    for (unsigned int i = 1; i <= n; ++i)
      profile_log[i] =
          profile_log[i - 1] +
          0.5 * (profile_slope[i - 1] + profile_slope[i]) * (s[i] - s[i - 1]);
    // Normalisation: int 2 pi s w(s) ds, Simpson on each interval of the grid
    // (ln w is quadratic there); the peak is at s = 0 (g <= 0), so no
    // overflow.
    double z = 0;
    for (unsigned int i = 0; i < n; ++i)
    {
      const double sm = 0.5 * (s[i] + s[i + 1]);
      z +=
          (s[i + 1] - s[i]) / 6 *
          (s[i] * std::exp(profile_log[i]) + 4 * sm * std::exp(profile_log_weight(sm)) +
           s[i + 1] * std::exp(profile_log[i + 1]));
    }
    const double log_z = std::log(2 * M_PI * z);
    for (auto &l : profile_log)
      l -= log_z;
    weight_mean = reference_mean;
  }

  double
  FokkerPlanckProblem::profile_log_weight(const double s, double *slope) const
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

  std::string
  FokkerPlanckProblem::unknown_description() const
  {
    if (unknown == Unknown::density)
      return "density";
    if (unknown == Unknown::profile_ratio)
      return "profile-ratio";
    if (weight_variance == 1.0 && weight_mean == reference_mean)
      return "gaussian-ratio";
    std::ostringstream out;
    out << std::setprecision(4) << "gaussian-ratio (own weight: width "
        << std::sqrt(weight_variance) << " at " << weight_mean[0] << ", "
        << weight_mean[1] << ")";
    return out.str();
  }

  double
  FokkerPlanckProblem::weight(const Point<2> &v) const
  {
    if (unknown == Unknown::profile_ratio)
      return std::exp(
          profile_log_weight(std::hypot(v[0] - weight_mean[0], v[1] - weight_mean[1])));
    return unknown == Unknown::gaussian_ratio
               ? gaussian(v, weight_mean, weight_variance)
               : 1.0;
  }

  void
  FokkerPlanckProblem::assemble()
  {
    const Stopwatch    stopwatch;
    const QGauss<2>    quadrature(fe.degree + 2);
    FEValues<2>        fe_values(fe,
                          quadrature,
                          update_values | update_gradients | update_quadrature_points |
                              update_JxW_values);
    const unsigned int n_q = quadrature.size(), n_dofs_cell = fe.n_dofs_per_cell();
    FullMatrix<double> cell_mass(n_dofs_cell), cell_op(n_dofs_cell);
    Vector<double>     cell_c(n_dofs_cell);
    std::vector<types::global_dof_index> dofs(n_dofs_cell);
    std::vector<Vec2>                    velocities(n_q);
    FluxCoefficients                     coefficients;
    std::vector<Tensor<1, 2>>            drift_scaled(n_q);
    std::vector<Tensor<2, 2>>            diffusion_scaled(n_q);
    std::vector<double>                  w(n_q), loss(n_q);
    std::vector<const GainTerm *>        gains;
    for (const auto &e : effects)
      for (const GainTerm *g : e->gain_terms())
        gains.push_back(g);
    const unsigned int          n_gains = gains.size();
    std::vector<Vector<double>> cell_target(n_gains, Vector<double>(n_dofs_cell)),
        cell_source(n_gains, Vector<double>(n_dofs_cell));

    // J' = (tau/v_s) A P' - (tau/v_s^2) B grad' P'; r' = tau r; the gain's
    // target is a density (P' = P v_s^2), its source a rate (tau source).
    const double drift_factor     = scaled.time / scaled.velocity;
    const double diffusion_factor = scaled.time / (scaled.velocity * scaled.velocity);
    const double density_factor   = scaled.velocity * scaled.velocity;

    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      for (unsigned int q = 0; q < n_q; ++q)
      {
        const Point<2> &v = fe_values.quadrature_point(q);
        velocities[q]     = {{v[0] * scaled.velocity, v[1] * scaled.velocity}};
      }
      const Stopwatch coefficient_stopwatch;
      coefficients.reset(n_q);
      for (const auto &e : effects)
        e->add_flux_coefficients(velocities, coefficients);
      if (combined.has_loss)
      {
        loss.assign(n_q, 0.0);
        for (const auto &e : effects)
          e->add_loss_rate(velocities, loss);
      }
      coefficient_seconds += coefficient_stopwatch.seconds();

      for (unsigned int q = 0; q < n_q; ++q)
      {
        const Point<2> &v = fe_values.quadrature_point(q);
        w[q]              = weight(v);
        Tensor<2, 2> B;
        Tensor<1, 2> a;
        for (unsigned int i = 0; i < 2; ++i)
        {
          a[i] = drift_factor * coefficients.drift[q][i];
          for (unsigned int j = 0; j < 2; ++j)
            B[i][j] = diffusion_factor * coefficients.diffusion[q][i][j];
        }
        // A - B grad ln w, grad ln w = -(v - m_w)/s_w for the Gaussian weight
        // of mean m_w and variance s_w, g(s) (v - m_w)/s for the profile.
        if (unknown == Unknown::gaussian_ratio)
        {
          Tensor<1, 2> c;
          c[0] = (v[0] - weight_mean[0]) / weight_variance;
          c[1] = (v[1] - weight_mean[1]) / weight_variance;
          a += B * c;
        }
        else if (unknown == Unknown::profile_ratio)
        {
          const double dx = v[0] - weight_mean[0], dy = v[1] - weight_mean[1];
          const double s = std::hypot(dx, dy);
          if (s > 0)
          {
            double g = 0;
            profile_log_weight(s, &g);
            Tensor<1, 2> c;
            c[0] = -g * dx / s;
            c[1] = -g * dy / s;
            a += B * c;
          }
        }
        drift_scaled[q]     = a;
        diffusion_scaled[q] = B;
      }

      cell_mass = 0;
      cell_op   = 0;
      cell_c    = 0;
      for (unsigned int k = 0; k < n_gains; ++k)
      {
        cell_target[k] = 0;
        cell_source[k] = 0;
        for (unsigned int q = 0; q < n_q; ++q)
        {
          const double target =
              gains[k]->target(velocities[q]) * density_factor * fe_values.JxW(q);
          const double source =
              gains[k]->source(velocities[q]) * scaled.time * w[q] * fe_values.JxW(q);
          for (unsigned int i = 0; i < n_dofs_cell; ++i)
          {
            cell_target[k](i) += fe_values.shape_value(i, q) * target;
            cell_source[k](i) += fe_values.shape_value(i, q) * source;
          }
        }
      }
      for (unsigned int q = 0; q < n_q; ++q)
      {
        const double wJxW = w[q] * fe_values.JxW(q);
        for (unsigned int i = 0; i < n_dofs_cell; ++i)
        {
          const double        phi_i      = fe_values.shape_value(i, q);
          const Tensor<1, 2> &grad_phi_i = fe_values.shape_grad(i, q);
          const Tensor<1, 2>  Bt_grad_i  = transpose(diffusion_scaled[q]) * grad_phi_i;
          const double        a_grad_i   = drift_scaled[q] * grad_phi_i;
          cell_c(i) += phi_i * wJxW;
          for (unsigned int j = 0; j < n_dofs_cell; ++j)
          {
            const double phi_j = fe_values.shape_value(j, q);
            cell_mass(i, j) += phi_i * phi_j * wJxW;
            cell_op(i, j) +=
                (a_grad_i * phi_j - Bt_grad_i * fe_values.shape_grad(j, q)) * wJxW;
          }
        }
        if (combined.has_loss)
        {
          const double rate = scaled.time * loss[q] * wJxW;
          for (unsigned int i = 0; i < n_dofs_cell; ++i)
            for (unsigned int j = 0; j < n_dofs_cell; ++j)
              cell_op(i, j) -=
                  rate * fe_values.shape_value(i, q) * fe_values.shape_value(j, q);
        }
      }
      cell->get_dof_indices(dofs);
      mass.add(dofs, cell_mass);
      op.sparse().add(dofs, cell_op);
      for (unsigned int i = 0; i < n_dofs_cell; ++i)
      {
        mass_functional(dofs[i]) += cell_c(i);
        for (unsigned int k = 0; k < n_gains; ++k)
        {
          op.low_rank().U[k](dofs[i]) += cell_target[k](i);
          op.low_rank().V[k](dofs[i]) += cell_source[k](i);
        }
      }
    }
    normalise_gain();
    for (const auto &e : effects)
      if (e->jump_kernel() != nullptr)
        assemble_jump_kernel(
            dof_handler,
            fe,
            *e->jump_kernel(),
            scaled.velocity,
            scaled.time,
            [this](const Point<2> &v) { return weight(v); },
            op.sparse(),
            scene.progress);
    if (combined.has_jump_kernel)
      prune_far_field();
    assembly_seconds = stopwatch.seconds();
  }

  void
  FokkerPlanckProblem::prune_far_field()
  {
    // The jump kernel's pattern holds every cell within the kernel's reach,
    // but most far couplings carry W ~ exp(-(jump/width)^2/2): entries below
    // 1e-15 of their column's diagonal are moved onto that diagonal (the mass
    // that would jump that far stays put), which keeps every column sum, and
    // so the discrete mass, exactly as assembled, and the pattern shrinks to
    // what matters (every product and solve pays for the pattern).
    constexpr double   threshold = 1e-15;
    const unsigned int n         = dof_handler.n_dofs();
    const auto        &S         = op.sparse();
    Vector<double>     diagonal(n), moved(n);
    for (unsigned int j = 0; j < n; ++j)
      diagonal(j) = std::abs(S.diag_element(j));
    DynamicSparsityPattern dsp(n);
    for (unsigned int i = 0; i < n; ++i)
      for (auto it = S.begin(i); it != S.end(i); ++it)
      {
        const unsigned int j = it->column();
        if (near_sparsity.exists(i, j) ||
            std::abs(it->value()) > threshold * diagonal(j))
          dsp.add(i, j);
        else
          moved(j) += it->value();
      }
    SparsityPattern pruned;
    pruned.copy_from(dsp);
    n_pruned_entries = sparsity.n_nonzero_elements() - pruned.n_nonzero_elements();
    SparseMatrix<double> S_new(pruned), mass_new(pruned);
    for (unsigned int i = 0; i < n; ++i)
    {
      for (auto it = pruned.begin(i); it != pruned.end(i); ++it)
      {
        S_new.set(i, it->column(), S.el(i, it->column()));
        mass_new.set(i, it->column(), mass.el(i, it->column()));
      }
      S_new.add(i, i, moved(i));
    }
    op.sparse().clear();
    mass.clear();
    sparsity.copy_from(pruned);
    op.sparse().reinit(sparsity);
    mass.reinit(sparsity);
    for (unsigned int i = 0; i < n; ++i)
      for (auto it = S_new.begin(i); it != S_new.end(i); ++it)
      {
        op.sparse().set(i, it->column(), it->value());
        mass.set(i, it->column(), mass_new.el(i, it->column()));
      }
  }

  void
  FokkerPlanckProblem::normalise_gain()
  {
    // sum_i U_ik = int target_k over the domain, 1 minus the part of the
    // target outside it. Scaling the column to sum 1 puts that part back
    // inside (in proportion to the target) and makes 1^T U V^T = V^T, the
    // column sums of the loss when the loss rate is the sum of the sources:
    // the discrete mass is then conserved to round-off.
    for (auto &u : op.low_rank().U)
    {
      const double total = u.mean_value() * u.size();
      AssertThrow(total > 0,
                  ExcMessage("a gain term's target distribution lies outside the "
                             "velocity domain; enlarge Mesh/Domain half width."));
      u /= total;
    }
  }

  Vector<double>
  FokkerPlanckProblem::dof_weights() const
  {
    std::vector<Point<2>> points(dof_handler.n_dofs());
    DoFTools::map_dofs_to_support_points(MappingQ1<2>(), dof_handler, points);
    Vector<double> w(dof_handler.n_dofs());
    for (unsigned int i = 0; i < points.size(); ++i)
      w(i) = std::max(weight(points[i]), 1e-280);
    return w;
  }

  std::function<double(const Point<2> &)>
  FokkerPlanckProblem::initial_density() const
  {
    // P0' in scaled units.
    const auto &ic = scene.initial;
    if (ic.type == "gaussian")
    {
      const Vec2 mean = {{ic.mean[0] / scaled.velocity, ic.mean[1] / scaled.velocity}};
      const double variance = ic.temperature / scaled.T_ref;
      return [mean, variance](const Point<2> &v)
      { return gaussian(v, mean, variance); };
    }
    else
    {
      const auto   parsed = parse_initial_function(ic);
      const double vs     = scaled.velocity;
      return [parsed, vs](const Point<2> &v)
      { return parsed->value(Point<2>(v[0] * vs, v[1] * vs)); };
    }
  }

  namespace
  {
    /// Points, weights and P0 values of a composite rule on the unit cell.
    struct CellRule
    {
      std::vector<Point<2>> points;
      std::vector<double>   weights, values;
    };

    /// The rule for int phi_i P0 on one cell where P0 may have a step (a
    /// function initial condition): the square [lo, lo + side]^2 of the unit
    /// cell, whose integral by the Gauss rule \p base is \p integral, is
    /// compared with the sum over its four quarters by the same rule; where
    /// they differ by more than \p tolerance times the square's area the
    /// quarters are split again, down to \p max_depth levels or until
    /// \p budget evaluations of P0 are spent. Gauss on a cell a step crosses
    /// errs by about the step times the cut part of the cell: each level halves
    /// that (docs/stability.md, "A discontinuous start").
    void
    refine_rule(const std::function<double(const Point<2> &)> &p0_unit,
                const Quadrature<2>                           &base,
                const Point<2>                                &lo,
                const double                                   side,
                const double                                   integral,
                const unsigned int                             depth,
                const unsigned int                             max_depth,
                const double                                   tolerance,
                std::size_t                                   &budget,
                CellRule                                      &rule)
    {
      const unsigned int      nq = base.size();
      CellRule                quarters;
      std::array<double, 4>   I{};
      std::array<Point<2>, 4> corner;
      for (unsigned int c = 0; c < 4; ++c)
      {
        corner[c] = lo + Point<2>((c % 2) * side / 2, (c / 2) * side / 2);
        for (unsigned int q = 0; q < nq; ++q)
        {
          const Point<2> x = corner[c] + (side / 2) * base.point(q);
          const double   w = base.weight(q) * side * side / 4, value = p0_unit(x);
          quarters.points.push_back(x);
          quarters.weights.push_back(w);
          quarters.values.push_back(value);
          I[c] += w * value;
        }
      }
      budget -= std::min<std::size_t>(budget, 4 * nq);
      const double sum = I[0] + I[1] + I[2] + I[3];
      if (depth + 1 >= max_depth || budget == 0 ||
          std::abs(sum - integral) <= tolerance * side * side)
      {
        rule.points.insert(
            rule.points.end(), quarters.points.begin(), quarters.points.end());
        rule.weights.insert(
            rule.weights.end(), quarters.weights.begin(), quarters.weights.end());
        rule.values.insert(
            rule.values.end(), quarters.values.begin(), quarters.values.end());
        return;
      }
      for (unsigned int c = 0; c < 4; ++c)
        refine_rule(p0_unit,
                    base,
                    corner[c],
                    side / 2,
                    I[c],
                    depth + 1,
                    max_depth,
                    tolerance,
                    budget,
                    rule);
    }
  } // namespace

  Vector<double>
  FokkerPlanckProblem::initial_condition() const
  {
    // Weighted L2 projection M h0 = int phi_i P0'.
    const auto &ic = scene.initial;
    const auto  p0 = initial_density();

    const QGauss<2>                      quadrature(fe.degree + 3);
    const unsigned int                   n_cell = fe.n_dofs_per_cell();
    Vector<double>                       rhs(dof_handler.n_dofs()), cell_rhs(n_cell);
    std::vector<double>                  all_cell_rhs;
    std::vector<types::global_dof_index> dofs(n_cell);
    double                               total = 0, min_value = 0;
    std::array<double, 4>                moments{}; // int P0 (1, vx, vy, |v|^2)
    const auto add_moments = [&moments](const Point<2> &v, const double P_dv)
    {
      moments[0] += P_dv;
      moments[1] += v[0] * P_dv;
      moments[2] += v[1] * P_dv;
      moments[3] += v.norm_square() * P_dv;
    };
    const auto check = [&](const double value)
    {
      AssertThrow(std::isfinite(value),
                  ExcMessage("Initial condition/Function expression is not finite "
                             "somewhere on the velocity domain."));
      min_value = std::min(min_value, value);
    };
    if (ic.type == "gaussian")
    {
      // Smooth: the Gauss rule on each cell.
      FEValues<2> fe_values(
          fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
      for (const auto &cell : dof_handler.active_cell_iterators())
      {
        fe_values.reinit(cell);
        cell_rhs = 0;
        for (unsigned int q = 0; q < quadrature.size(); ++q)
        {
          const double value = p0(fe_values.quadrature_point(q));
          check(value);
          total += value * fe_values.JxW(q);
          add_moments(fe_values.quadrature_point(q), value * fe_values.JxW(q));
          for (unsigned int i = 0; i < n_cell; ++i)
            cell_rhs(i) += fe_values.shape_value(i, q) * value * fe_values.JxW(q);
        }
        cell->get_dof_indices(dofs);
        for (unsigned int i = 0; i < n_cell; ++i)
        {
          rhs(dofs[i]) += cell_rhs(i);
          all_cell_rhs.push_back(cell_rhs(i));
        }
      }
    }
    else
    {
      // A function may have steps: each cell's rule is refined where its
      // quarters disagree (refine_rule), to 1e-13 of max P0 per unit of the
      // cell's area, 10 levels at most (1/1024 of the cell), and 2e7
      // evaluations of P0 in all. The cells are rectangles (fe/velocity_mesh.h):
      // x = v0 + xi (v1 - v0) + eta (v2 - v0), JxW = weight * |cell|.
      const auto to_real = [](const auto &cell, const Point<2> &xi)
      {
        const Point<2> v0 = cell->vertex(0);
        return Point<2>(v0[0] + xi[0] * (cell->vertex(1)[0] - v0[0]),
                        v0[1] + xi[1] * (cell->vertex(2)[1] - v0[1]));
      };
      double max_value = 0;
      for (const auto &cell : dof_handler.active_cell_iterators())
        for (unsigned int q = 0; q < quadrature.size(); ++q)
        {
          const double value = p0(to_real(cell, quadrature.point(q)));
          check(value);
          max_value = std::max(max_value, value);
        }
      constexpr unsigned int max_depth = 8;
      std::size_t            budget    = 20'000'000;
      for (const auto &cell : dof_handler.active_cell_iterators())
      {
        const auto p0_unit  = [&](const Point<2> &xi) { return p0(to_real(cell, xi)); };
        double     integral = 0;
        for (unsigned int q = 0; q < quadrature.size(); ++q)
          integral += quadrature.weight(q) * p0_unit(quadrature.point(q));
        CellRule rule;
        refine_rule(p0_unit,
                    quadrature,
                    Point<2>(0, 0),
                    1.0,
                    integral,
                    0,
                    max_depth,
                    1e-13 * max_value,
                    budget,
                    rule);
        const double area = cell->measure();
        cell_rhs          = 0;
        for (unsigned int q = 0; q < rule.points.size(); ++q)
        {
          check(rule.values[q]);
          const double value = rule.values[q] * rule.weights[q] * area;
          total += value;
          add_moments(to_real(cell, rule.points[q]), value);
          for (unsigned int i = 0; i < n_cell; ++i)
            cell_rhs(i) += fe.shape_value(i, rule.points[q]) * value;
        }
        cell->get_dof_indices(dofs);
        for (unsigned int i = 0; i < n_cell; ++i)
        {
          rhs(dofs[i]) += cell_rhs(i);
          all_cell_rhs.push_back(cell_rhs(i));
        }
      }
    }
    AssertThrow(min_value >= 0 && total > 0,
                ExcMessage("Initial condition: the distribution must be non-negative "
                           "with positive mass on the domain."));
    if (ic.type == "function")
    {
      // The Gaussian keeps its (domain-truncated) mass. Normalise a function by sum_i
      // b_i, the discrete mass c^T h of the projection (c = M 1): the mass is then 1 to
      // round-off.
      const double discrete = std::accumulate(rhs.begin(), rhs.end(), 0.0);
      rhs /= discrete;
      for (auto &b : all_cell_rhs)
        b /= discrete;
    }
    // A step in P0 overshoots below 0 (Gibbs): limit to P >= 0 with the mass
    // kept (fe/positive_projection.h); a non-negative projection is returned
    // as it is.
    auto h = positive_projection(
        dof_handler,
        solve_mass(rhs),
        [this](const Point<2> &v) { return weight(v); },
        QGauss<2>(fe.degree + 2),
        all_cell_rhs,
        &initial_projection);
    const double mx = moments[1] / moments[0], my = moments[2] / moments[0];
    initial_projection.T_tr_function =
        scaled.T_ref * (moments[3] / moments[0] - mx * mx - my * my) / 2.0;
    return h;
  }

  Vector<double>
  FokkerPlanckProblem::project_density(const std::function<double(const Point<2> &)> &p,
                                       const unsigned int n_points) const
  {
    const QGauss<2> quadrature(n_points);
    FEValues<2>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    Vector<double> rhs(dof_handler.n_dofs()), cell_rhs(fe.n_dofs_per_cell());
    std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      cell_rhs = 0;
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const double value = p(fe_values.quadrature_point(q)) * fe_values.JxW(q);
        for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
          cell_rhs(i) += fe_values.shape_value(i, q) * value;
      }
      cell->get_dof_indices(dofs);
      for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
        rhs(dofs[i]) += cell_rhs(i);
    }
    return solve_mass(rhs);
  }

  Vector<double>
  FokkerPlanckProblem::solve_mass(const Vector<double> &rhs) const
  {
    // The mass matrix is local: with a jump kernel's wide pattern, factorise
    // its entries on the neighbour pattern only (the others are zero).
    SparseMatrix<double> near_mass;
    if (op.near_field() != nullptr)
      restrict_to_pattern(mass, *op.near_field(), near_mass);
    // Symmetric positive definite: CHOLMOD's Cholesky (fe/sparse_cholesky.h).
    SparseCholesky solver;
    solver.initialize(op.near_field() != nullptr ? near_mass : mass);
    Vector<double> h(dof_handler.n_dofs());
    solver.vmult(h, rhs);
    return h;
  }

  Vector<double>
  FokkerPlanckProblem::constrained_solve(const Vector<double> &rhs,
                                         const double          target_mass) const
  {
    // K h = rhs with c^T h = mass. The zero-flux K has zero column sums (1^T K =
    // 0), so any one row is redundant, and the null space is the stationary
    // state. Replace the row of the degree of freedom nearest the stationary
    // mean (where P is largest) by h_r = 1 (homogeneous solution h0) or h_r = 0
    // (particular solution hp, only with a source), solve both with one LU, and
    // fix the mass with h = hp + t h0.
    // Why not the bordered system [K c; c^T 0] [h; lambda] = [rhs; mass]: its
    // multiplier, zero for a compatible right-hand side, comes out at round-off
    // and acts as a source c_i lambda in every row. Where c_i (the cell area)
    // is large and P tiny, the far field of a power-law tail (P ~ 1e-25 of its
    // peak at 1e3 thermal speeds), that source swamps the solution: at M = 2,
    // alpha = 1 it scattered a2 by 3e-4 between meshes.
    const unsigned int    n = dof_handler.n_dofs();
    std::vector<Point<2>> points(n);
    DoFTools::map_dofs_to_support_points(MappingQ1<2>(), dof_handler, points);
    const Point<2> centre(reference_mean[0], reference_mean[1]);
    unsigned int   pinned = 0;
    for (unsigned int i = 1; i < n; ++i)
      if (points[i].distance_square(centre) < points[pinned].distance_square(centre))
        pinned = i;

    SparseMatrix<double> matrix(sparsity);
    matrix.copy_from(op.sparse());
    for (auto it = matrix.begin(pinned); it != matrix.end(pinned); ++it)
      it->value() = (it->column() == pinned) ? 1.0 : 0.0;
    // A jump kernel's wide pattern: GMRES on the whole matrix, preconditioned
    // by the factorised near field (at M = 2 the pattern is dense).
    OperatorSolver solver;
    solver.initialize(matrix, op.low_rank().without_row(pinned), op.near_field());
    const auto solve = [&](Vector<double> &x, const Vector<double> &b)
    { solver.vmult(x, b); };

    Vector<double> unit(n), h(n);
    unit(pinned) = 1.0;
    solve(h, unit);
    const double c_h0 = mass_functional * h;
    if (rhs.l2_norm() == 0)
    {
      h *= target_mass / c_h0;
      return h;
    }
    Vector<double> source = rhs, hp(n);
    source(pinned)        = 0.0;
    solve(hp, source);
    hp.add((target_mass - mass_functional * hp) / c_h0, h);
    return hp;
  }

  Vector<double>
  FokkerPlanckProblem::stationary_solution() const
  {
    return constrained_solve(Vector<double>(dof_handler.n_dofs()), 1.0);
  }

  Vector<double>
  FokkerPlanckProblem::stationary_solution(
      const std::function<double(const Point<2> &)> &source,
      const double                                   target_mass) const
  {
    // 0 = K h + b with b_i = int phi_i s (the test functions are phi_i, the
    // trial functions w phi_j).
    const QGauss<2> quadrature(fe.degree + 3);
    FEValues<2>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    Vector<double> b(dof_handler.n_dofs()), cell_b(fe.n_dofs_per_cell());
    std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      cell_b = 0;
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const double value = source(fe_values.quadrature_point(q)) * fe_values.JxW(q);
        for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
          cell_b(i) += fe_values.shape_value(i, q) * value;
      }
      cell->get_dof_indices(dofs);
      for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
        b(dofs[i]) -= cell_b(i);
    }
    return constrained_solve(b, target_mass);
  }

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
    // The cells are axis-aligned rectangles (subdivided_hyper_rectangle), so
    // the map to the unit cell is affine per axis.
    const Point<2> v(V[0] / scaled.velocity, V[1] / scaled.velocity);
    std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      const Point<2> lo = cell->vertex(0), hi = cell->vertex(3);
      if (v[0] < lo[0] || v[0] > hi[0] || v[1] < lo[1] || v[1] > hi[1])
        continue;
      const Point<2> unit((v[0] - lo[0]) / (hi[0] - lo[0]),
                          (v[1] - lo[1]) / (hi[1] - lo[1]));
      cell->get_dof_indices(dofs);
      double value = 0;
      for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
        value += h(dofs[i]) * fe.shape_value(i, unit);
      return weight(v) * value / (scaled.velocity * scaled.velocity);
    }
    return std::numeric_limits<double>::quiet_NaN();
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
