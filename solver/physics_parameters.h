#pragma once
// The scene's Physics subsection. Its struct, kernels::PhysicalParameters,
// lives in kernels/, which does not include deal.II, so its entries are
// declared and parsed here, beside the other settings (solver/settings.h).

#include <kernels/gas.h>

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
} // namespace granbath
