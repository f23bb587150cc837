#pragma once
// The one explicit list of effects (no static-initialiser tricks), and the
// single source of truth about them: the scene's Patterns::Selection strings
// and their documentation, the compare task's rows and the tests' model lists
// are all built from it.
//
// An entry belongs to a *slot*: the bath is an on/off toggle (Effects/Bath),
// the gas model an exclusive choice (Effects/Gas model) whose
// Patterns::Selection is built from the registered names (plus "none"), so a
// misspelt model fails at parse time listing the valid ones. Entries that own
// parameters declare them in subsection Effects/<subsection>.

#include <solver/effect.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace granbath
{
  struct FeSettings;

  enum class EffectSlot
  {
    bath,     ///< Effects/Bath = true|false
    gas_model ///< Effects/Gas model = none|<name>|...
  };

  enum class EffectRole
  {
    physics,      ///< a model of the paper's physics: compared, documented
    experimental, ///< physics still under validation: runs, not compared yet
    test          ///< a closed-form check of the solver machinery (not compared)
  };

  /// Creates an effect in d dimensions from the scene's context and its
  /// Effects/<subsection> parameters.
  template <int dim>
  using EffectFactory = std::function<std::unique_ptr<Effect<dim>>(
      const EffectContext &, dealii::ParameterHandler &)>;

  struct EffectEntry
  {
    std::string name;        ///< value in the scene, e.g. "langevin"
    EffectSlot  slot;        ///< which scene entry selects it
    EffectRole  role;        ///< physics model or solver test
    std::string subsection;  ///< subsection of "Effects" it owns; "" if none
    std::string description; ///< one line for --print-parameters and docs
    std::function<void(dealii::ParameterHandler &)> declare_parameters;
    /// The effect in d = 2; every effect has one.
    EffectFactory<2> create_2d;
    /// The effect in d = 3; empty where the effect has no 3D form yet
    /// (runs_in(3) is false, and a 3D scene choosing it is a one-line error).
    EffectFactory<3> create_3d = {};

    /// Whether the effect exists in d = \p dimension.
    bool
    runs_in(unsigned int dimension) const;
  };

  /// The effect of \p entry in d = \p dim (the registry's factory for it).
  template <int dim>
  std::unique_ptr<Effect<dim>>
  create_effect(const EffectEntry        &entry,
                const EffectContext      &context,
                dealii::ParameterHandler &parameters);

  const std::vector<EffectEntry> &
  effect_registry();

  /// "none|a|b" for the gas-model slot (the Patterns::Selection).
  std::string
  gas_model_selection();

  /// The documentation of Effects/Gas model: one line per registered model.
  std::string
  gas_model_documentation();

  /// The registered gas models of the physics role, in registry order (the
  /// compare task's rows).
  std::vector<std::string>
  physics_gas_models();

  /// The entry called \p name (throws std::logic_error if unknown: the
  /// pattern should have caught it).
  const EffectEntry &
  find_effect(const std::string &name);

  /// Declare subsection Effects: Bath, Gas model (the registered names),
  /// Enskog correction, and the subsection of every entry that owns
  /// parameters.
  void
  declare_effect_parameters(dealii::ParameterHandler &prm);

  /// Effects/Bath, Gas model and Enskog correction into \p settings; an
  /// effect reads its own subsection when it is created.
  void
  parse_effect_parameters(dealii::ParameterHandler &prm, FeSettings &settings);
} // namespace granbath
