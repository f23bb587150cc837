#include "settings.h"

#include <solver/effect_registry.h>

namespace granbath
{
  std::vector<std::string>
  FeSettings::active_effects() const
  {
    std::vector<std::string> names;
    for (const auto &e : effect_registry())
      if ((e.slot == EffectSlot::bath && bath) ||
          (e.slot == EffectSlot::gas_model && gas_model == e.name))
        names.push_back(e.name);
    return names;
  }

  kernels::GasState
  FeSettings::gas_state() const
  {
    return kernels::gas_state(physics);
  }

  kernels::LangevinTheory
  FeSettings::reference_theory() const
  {
    return kernels::langevin_theory(physics, gas_state(), bath, gas_model != "none");
  }
} // namespace granbath
