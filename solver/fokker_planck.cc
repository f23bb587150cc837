// FokkerPlanckProblem: its effects, their properties and the choices made from them,
// the unknown it solves for, what it covers. The other parts:
// fokker_planck_{mesh,unknown,assembly,projection,solve,diagnostics}.cc.
#include <solver/fokker_planck.h>
#include <solver/fokker_planck_parts.h>

#include <kernels/text.h>
#include <solver/effect_registry.h>

#include <deal.II/base/function_parser.h>
#include <deal.II/base/parameter_handler.h>

#include <cmath>
#include <iostream>
#include <map>
#include <sstream>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// The scene's active effects, in registry order, each reading its own
    /// subsection Effects/<subsection> of the scene's parameters.
    template <int dim>
    std::vector<std::unique_ptr<Effect<dim>>>
    make_scene_effects(const FeSettings &scene)
    {
      const kernels::GasState                   gas = scene.gas_state();
      const EffectContext                       context{scene.physics, gas};
      std::vector<std::unique_ptr<Effect<dim>>> effects;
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
            effects.push_back(create_effect<dim>(
                entry, context, scene.parameters ? *scene.parameters : dummy));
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

  template <int dim>
  std::shared_ptr<Function<dim>>
  parse_initial_function(const InitialConditionSettings &ic)
  {
    auto                          parsed = std::make_shared<FunctionParser<dim>>(1);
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
      parsed->initialize(dim == 2 ? "vx,vy" : "vx,vy,vz", ic.expression, constants);
      // deal.II 9.4 parses on the first evaluation: force it here.
      (void)parsed->value(Point<dim>());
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
    template <int dim>
    EffectProperties
    combine(const std::vector<std::unique_ptr<Effect<dim>>> &effects)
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
        all.temperature_by_closure =
            all.temperature_by_closure || p.temperature_by_closure;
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
    resolve_unknown(const FeSettings::UnknownChoice asked,
                    const EffectProperties         &properties)
    {
      if (asked == FeSettings::UnknownChoice::density)
        return Unknown::density;
      if (asked == FeSettings::UnknownChoice::gaussian_ratio)
        return Unknown::gaussian_ratio;
      if (asked == FeSettings::UnknownChoice::profile_ratio)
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
    // Built in the scene's dimension: an effect's kernels refuse the other.
    if (settings.physics.dimension == 3)
      return combine(make_scene_effects<3>(settings));
    return combine(make_scene_effects<2>(settings));
  }

  template <int dim>
  FokkerPlanckProblem<dim>::FokkerPlanckProblem(const FeSettings &settings)
      : FokkerPlanckProblem(settings, make_scene_effects<dim>(settings), std::nullopt)
  {
  }

  template <int dim>
  FokkerPlanckProblem<dim>::FokkerPlanckProblem(
      const FeSettings &settings, std::vector<std::unique_ptr<Effect<dim>>> effects_)
      : FokkerPlanckProblem(settings, std::move(effects_), std::nullopt)
  {
  }

  template <int dim>
  FokkerPlanckProblem<dim>::FokkerPlanckProblem(const FeSettings      &settings,
                                                const MeshDesign<dim> &design_)
      : FokkerPlanckProblem(settings, make_scene_effects<dim>(settings), design_)
  {
  }

  template <int dim>
  Unknown
  FokkerPlanckProblem<dim>::unknown_on(const FeSettings      &settings,
                                       const MeshDesign<dim> &design)
  {
    return FokkerPlanckProblem(
               settings, make_scene_effects<dim>(settings), design, true)
        .unknown;
  }

  template <int dim>
  FokkerPlanckProblem<dim>::FokkerPlanckProblem(
      const FeSettings                         &settings,
      std::vector<std::unique_ptr<Effect<dim>>> effects_,
      std::optional<MeshDesign<dim>>            design_,
      const bool                                unknown_only_)
      : scene(settings), gas(settings.gas_state()), theory(settings.reference_theory()),
        effects(std::move(effects_)), combined(combine(effects)),
        design(std::move(design_)), unknown_only(unknown_only_), fe(settings.degree),
        dof_handler(triangulation)
  {
    Assert(!design ||
               (settings.mesh.half_width == 0 && settings.mesh.core_half_width == 0),
           ExcMessage("a mesh design needs the automatic domain and core"));
    unknown         = resolve_unknown(scene.unknown, combined);
    scaled.T_ref    = theory.T_tr;
    scaled.M        = scene.physics.intruder_mass;
    scaled.velocity = std::sqrt(theory.T_tr / scaled.M);
    scaled.time     = theory.relaxation_time();
    for (unsigned int d = 0; d < dim; ++d)
      reference_mean[d] = theory.mean_velocity[d] / scaled.velocity;
    weight_mean = reference_mean;

    for (const auto &e : effects)
      names.push_back(e->name());
    exact_transient = combined.ornstein_uhlenbeck &&
                      scene.initial.type == InitialConditionSettings::Type::gaussian;

    setup_mesh();
    if (!unknown_only)
      assemble();
  }

  template <int dim> FokkerPlanckProblem<dim>::~FokkerPlanckProblem()
  {
    dof_handler.clear();
  }

  template <int dim>
  TimeSteppingSettings
  FokkerPlanckProblem<dim>::time_settings(const TimeSteppingSettings &time) const
  {
    TimeSteppingSettings resolved = time;
    if (resolved.preconditioner == TimeSteppingSettings::Preconditioner::automatic)
      // The exact factorisation of M - gamma K, whose solves (two sweeps of
      // its LU, no refinement) cost less than ILU(0)-GMRES's ~8 iterations:
      // 2.4-3.6x faster on the foundation bench, and ILU(0) stalls on
      // graded Kramers-Moyal far fields (docs/benchmarks.md, "Stage
      // solves"). A jump kernel factorises its near field.
      resolved.preconditioner = combined.has_jump_kernel
                                    ? TimeSteppingSettings::Preconditioner::near_field
                                    : TimeSteppingSettings::Preconditioner::direct;
    return resolved;
  }

  template <int dim>
  std::vector<std::array<double, dim + 1>>
  FokkerPlanckProblem<dim>::covered_states() const
  {
    if (design)
      return design->covered;
    std::array<double, dim + 1> reference;
    for (unsigned int d = 0; d < dim; ++d)
      reference[d] = reference_mean[d];
    reference[dim]                                   = 1.0;
    std::vector<std::array<double, dim + 1>> covered = {reference};
    if (scene.starts_from_initial_condition &&
        scene.initial.type == InitialConditionSettings::Type::gaussian)
    {
      std::array<double, dim + 1> start;
      for (unsigned int d = 0; d < dim; ++d)
        start[d] = scene.initial.mean[d] / scaled.velocity;
      start[dim] = std::sqrt(scene.initial.temperature / scaled.T_ref);
      covered.push_back(start);
    }
    return covered;
  }

  template <int dim>
  std::vector<std::array<double, dim + 1>>
  FokkerPlanckProblem<dim>::covered_distributions() const
  {
    auto covered = covered_states();
    if (design)
      return covered;
    for (const auto &g : combined.covered)
    {
      std::array<double, dim + 1> c;
      for (unsigned int d = 0; d < dim; ++d)
        c[d] = g.mean[d] / scaled.velocity;
      c[dim] = std::sqrt(g.temperature / scaled.T_ref);
      covered.push_back(c);
    }
    return covered;
  }

  template <int dim>
  std::vector<std::string>
  FokkerPlanckProblem<dim>::effect_summaries() const
  {
    std::vector<std::string> s;
    for (const auto &e : effects)
      s.push_back(e->summary());
    return s;
  }

  template <int dim>
  unsigned int
  FokkerPlanckProblem<dim>::n_dofs() const
  {
    return dof_handler.n_dofs();
  }

  template <int dim>
  unsigned int
  FokkerPlanckProblem<dim>::n_cells() const
  {
    return triangulation.n_active_cells();
  }

  template <int dim>
  double
  FokkerPlanckProblem<dim>::domain_half_width() const
  {
    double r = 0;
    for (const auto &v : triangulation.get_vertices())
      for (unsigned int d = 0; d < dim; ++d)
        r = std::max(r, std::abs(v[d]));
    return r;
  }

  template std::shared_ptr<Function<2>>
  parse_initial_function<2>(const InitialConditionSettings &);
  // The class for d = 2: the members defined here and in the header; the
  // other fokker_planck_*.cc instantiate theirs.
  template class FokkerPlanckProblem<2>;
  template std::shared_ptr<Function<3>>
  parse_initial_function<3>(const InitialConditionSettings &);
  template class FokkerPlanckProblem<3>;
} // namespace granbath
