#pragma once
// The scene's Physics subsection. Its struct, kernels::PhysicalParameters,
// lives in kernels/, which does not include deal.II, so its entries are
// declared and parsed here, beside the other settings (solver/settings.h).

#include <kernels/gas.h>

#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace granbath
{
  /// Declare subsection Physics in \p prm.
  void
  declare_physics_parameters(dealii::ParameterHandler &prm);

  /// Subsection Physics of \p prm; enskog_correction keeps its default
  /// (it is Effects/Enskog correction: parse_effect_parameters).
  kernels::PhysicalParameters
  parse_physics_parameters(dealii::ParameterHandler &prm);

  /// A velocity entry of a scene in d = \p dimension has d components, or
  /// the two-zero default (rest in any d); otherwise a one-line error that
  /// starts with \p what (the entry, e.g. "Physics/Gas mean velocity = '0.1, 0'").
  void
  check_velocity_components(const std::string         &what,
                            const std::vector<double> &components,
                            unsigned int               dimension);
} // namespace granbath
