#include "langevin_gas.h"

#include <sstream>

namespace granbath::effects
{
  LangevinGas::LangevinGas(const EffectContext &context)
  {
    // The gas-only theory gives gamma_g and T_g' without the bath's influence.
    const auto theory =
        kernels::langevin_theory(context.physics, context.gas, false, true);
    const double M = context.physics.intruder_mass;
    flux.drag_rate = theory.gamma_g / M;
    flux.diffusion = theory.gamma_g * theory.T_g_prime / (M * M);
    flux.mean      = context.physics.gas_mean_velocity;
  }

  std::string
  LangevinGas::name() const
  {
    return "langevin";
  }

  std::string
  LangevinGas::summary() const
  {
    std::ostringstream s;
    s << "langevin gas: drag rate gamma_g/M = " << flux.drag_rate
      << ", diffusion gamma_g T_g'/M^2 = " << flux.diffusion << ", gas mean u = ("
      << flux.mean[0] << ", " << flux.mean[1] << ")";
    return s.str();
  }
} // namespace granbath::effects
