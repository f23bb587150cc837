#pragma once
// The one explicit list of effects (STYLE.md: no static-initialiser tricks).
//
// An entry belongs to a *slot*: "Bath" is an on/off toggle, "Gas model" an
// exclusive choice whose Patterns::Selection is built from the registered names
// (plus "none"), so a misspelt model fails at parse time listing the valid ones.
// Entries that own parameters declare them in subsection Effects/<subsection>.

#include <solver/effect.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace granbath
{
  struct EffectEntry
  {
    std::string name;        ///< value in the scene, e.g. "langevin"
    std::string slot;        ///< "Bath" or "Gas model"
    std::string subsection;  ///< subsection of "Effects" it owns; "" if none
    std::string description; ///< one line for --print-parameters and docs
    std::function<void(dealii::ParameterHandler &)> declare_parameters;
    std::function<std::unique_ptr<Effect>(const EffectContext &,
                                          dealii::ParameterHandler &)>
        create;
  };

  const std::vector<EffectEntry> &
  effect_registry();

  /// "none|a|b" for the choice slot \p slot.
  std::string
  effect_selection(const std::string &slot);

  /// The entry called \p name in \p slot (throws if unknown: the pattern should
  /// have caught it).
  const EffectEntry &
  find_effect(const std::string &slot, const std::string &name);
} // namespace granbath
