#include "langevin_gas.h"

#include <sstream>

namespace granbath::effects
{
  template <int dim> LangevinGas<dim>::LangevinGas(const EffectContext &context)
  {
    // The gas-only theory gives gamma_g and T_g' without the bath's influence.
    const auto theory =
        kernels::langevin_theory(context.physics, context.gas, false, true);
    const double M       = context.physics.intruder_mass;
    this->flux.drag_rate = theory.gamma_g / M;
    this->flux.diffusion = theory.gamma_g * theory.T_g_prime / (M * M);
    for (unsigned int i = 0; i < dim; ++i)
      this->flux.mean[i] = context.physics.gas_mean_velocity[i];
  }

  template <int dim>
  std::string
  LangevinGas<dim>::name() const
  {
    return "langevin";
  }

  template <int dim>
  std::string
  LangevinGas<dim>::summary() const
  {
    std::ostringstream s;
    s << "langevin gas: drag rate gamma_g/M = " << this->flux.drag_rate
      << ", diffusion gamma_g T_g'/M^2 = " << this->flux.diffusion
      << ", gas mean u = (";
    for (unsigned int i = 0; i < dim; ++i)
      s << (i > 0 ? ", " : "") << this->flux.mean[i];
    s << ")";
    return s.str();
  }

  template class LangevinGas<2>;
  template class LangevinGas<3>;
} // namespace granbath::effects
