#include "effect_registry.h"

#include <solver/effects/bath.h>
#include <solver/effects/boltzmann_gas.h>
#include <solver/effects/kramers_moyal_gas.h>
#include <solver/effects/langevin_gas.h>
#include <solver/effects/relaxation_test.h>
#include <solver/settings.h>

#include <deal.II/base/parameter_handler.h>

#include <stdexcept>

namespace granbath
{
  namespace
  {
    template <class EffectType, int dim = 2>
    std::unique_ptr<Effect<dim>>
    make(const EffectContext &context, dealii::ParameterHandler &)
    {
      return std::make_unique<EffectType>(context);
    }

    void
    no_parameters(dealii::ParameterHandler &)
    {
    }
  } // namespace

  const std::vector<EffectEntry> &
  effect_registry()
  {
    using S = EffectSlot;
    using R = EffectRole;
    // One line per effect.
    static const std::vector<EffectEntry> registry = {
        {"bath",
         S::bath,
         R::physics,
         "",
         effects::Bath<2>::description,
         no_parameters,
         make<effects::Bath<2>>,
         make<effects::Bath<3>, 3>},
        {"langevin",
         S::gas_model,
         R::physics,
         "",
         effects::LangevinGas<2>::description,
         no_parameters,
         make<effects::LangevinGas<2>>,
         make<effects::LangevinGas<3>, 3>},
        {"kramers-moyal",
         S::gas_model,
         R::physics,
         "Kramers-Moyal",
         effects::KramersMoyalGas<2>::description,
         effects::KramersMoyalGas<2>::declare_parameters,
         effects::KramersMoyalGas<2>::create,
         effects::KramersMoyalGas<3>::create},
        {"boltzmann",
         S::gas_model,
         R::physics,
         "",
         effects::BoltzmannGas<2>::description,
         no_parameters,
         make<effects::BoltzmannGas<2>>,
         make<effects::BoltzmannGas<3>, 3>},
        {"relaxation-test",
         S::gas_model,
         R::test,
         "Relaxation test",
         effects::RelaxationTest<2>::description,
         effects::RelaxationTest<2>::declare_parameters,
         effects::RelaxationTest<2>::create,
         effects::RelaxationTest<3>::create},
    };
    return registry;
  }

  std::string
  gas_model_selection()
  {
    std::string names = "none";
    for (const auto &e : effect_registry())
      if (e.slot == EffectSlot::gas_model)
        names += "|" + e.name;
    return names;
  }

  std::string
  gas_model_documentation()
  {
    std::string text = "Collisions with the gas: 'none' (no gas collisions)";
    for (const auto &e : effect_registry())
    {
      if (e.slot != EffectSlot::gas_model)
        continue;
      text += "; '" + e.name + "' = " + e.description;
      if (e.role == EffectRole::test)
        text += " [solver test, not a physics model]";
      if (e.role == EffectRole::experimental)
        text +=
            " [experimental: under validation, not compared; docs/effect_boltzmann.md]";
    }
    text += ". Task = compare runs every physics model.";
    return text;
  }

  std::vector<std::string>
  physics_gas_models()
  {
    std::vector<std::string> names;
    for (const auto &e : effect_registry())
      if (e.slot == EffectSlot::gas_model && e.role == EffectRole::physics)
        names.push_back(e.name);
    return names;
  }

  template <int dim>
  std::unique_ptr<Effect<dim>>
  create_effect(const EffectEntry        &entry,
                const EffectContext      &context,
                dealii::ParameterHandler &parameters)
  {
    static_assert(dim == 2 || dim == 3, "effects exist for d = 2 and 3");
    if constexpr (dim == 2)
      return entry.create_2d(context, parameters);
    else
    {
      // Scene validation refuses a model without a 3D form first
      // (app/scene.cc); reaching here without one is a program error.
      if (!entry.create_3d)
        throw std::logic_error("effect '" + entry.name + "' has no d = 3 form");
      return entry.create_3d(context, parameters);
    }
  }

  bool
  EffectEntry::runs_in(const unsigned int dimension) const
  {
    return dimension == 2 || (dimension == 3 && create_3d != nullptr);
  }

  template std::unique_ptr<Effect<2>>
  create_effect<2>(const EffectEntry &,
                   const EffectContext &,
                   dealii::ParameterHandler &);
  template std::unique_ptr<Effect<3>>
  create_effect<3>(const EffectEntry &,
                   const EffectContext &,
                   dealii::ParameterHandler &);

  const EffectEntry &
  find_effect(const std::string &name)
  {
    for (const auto &e : effect_registry())
      if (e.name == name)
        return e;
    throw std::logic_error("no effect '" + name + "' in the registry");
  }

  void
  declare_effect_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Effects");
    {
      prm.declare_entry("Bath",
                        "true",
                        Bool(),
                        "Whether the thermal bath acts on the intruder. The gas is "
                        "always driven by the bath (that sets T_g).");
      prm.declare_entry("Gas model",
                        "langevin",
                        Selection(gas_model_selection()),
                        gas_model_documentation());
      prm.declare_entry("Enskog correction",
                        "true",
                        Bool(),
                        "true: g2 = (1 - 7 phi/16)/(1 - phi)^2 in chi and chi_g; "
                        "false: g2 = 1.");
      for (const auto &e : effect_registry())
        if (!e.subsection.empty())
        {
          prm.enter_subsection(e.subsection);
          e.declare_parameters(prm);
          prm.leave_subsection();
        }
    }
    prm.leave_subsection();
  }

  void
  parse_effect_parameters(dealii::ParameterHandler &prm, FeSettings &settings)
  {
    prm.enter_subsection("Effects");
    settings.bath                      = prm.get_bool("Bath");
    settings.gas_model                 = prm.get("Gas model");
    settings.physics.enskog_correction = prm.get_bool("Enskog correction");
    prm.leave_subsection();
  }
} // namespace granbath
