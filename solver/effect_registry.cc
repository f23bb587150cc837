#include "effect_registry.h"

#include <solver/effects/bath.h>
#include <solver/effects/kramers_moyal_gas.h>
#include <solver/effects/langevin_gas.h>

#include <deal.II/base/parameter_handler.h>

#include <stdexcept>

namespace granbath
{
  namespace
  {
    template <class EffectType>
    std::unique_ptr<Effect>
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
    // One line per effect.
    static const std::vector<EffectEntry> registry = {
        {"bath",
         "Bath",
         "",
         "thermal bath on the intruder: drag gamma_b, temperature T_b",
         no_parameters,
         make<effects::Bath>},
        {"langevin",
         "Gas model",
         "",
         "gas collisions, large-mass Langevin limit (Sec. 3.2)",
         no_parameters,
         make<effects::LangevinGas>},
        {"kramers-moyal",
         "Gas model",
         "Kramers-Moyal",
         "gas collisions, exact-coefficient Kramers-Moyal operator truncated at 2nd "
         "order",
         effects::KramersMoyalGas::declare_parameters,
         effects::KramersMoyalGas::create},
    };
    return registry;
  }

  std::string
  effect_selection(const std::string &slot)
  {
    std::string names = "none";
    for (const auto &e : effect_registry())
      if (e.slot == slot)
        names += "|" + e.name;
    return names;
  }

  const EffectEntry &
  find_effect(const std::string &slot, const std::string &name)
  {
    for (const auto &e : effect_registry())
      if (e.slot == slot && e.name == name)
        return e;
    throw std::logic_error("no effect '" + name + "' in slot '" + slot + "'");
  }
} // namespace granbath
