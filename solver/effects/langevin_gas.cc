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
    drag_rate      = theory.gamma_g / M;
    diffusion      = theory.gamma_g * theory.T_g_prime / (M * M);
    gas_mean       = context.physics.gas_mean_velocity;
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
    s << "langevin gas: drag rate gamma_g/M = " << drag_rate
      << ", diffusion gamma_g T_g'/M^2 = " << diffusion << ", gas mean u = ("
      << gas_mean[0] << ", " << gas_mean[1] << ")";
    return s.str();
  }

  double
  LangevinGas::energy_rate(const Vec2 &velocity) const
  {
    const double v_dot_c = velocity[0] * (velocity[0] - gas_mean[0]) +
                           velocity[1] * (velocity[1] - gas_mean[1]);
    return -2.0 * drag_rate * v_dot_c + 2.0 * 2.0 * diffusion;
  }

  void
  LangevinGas::add_flux_coefficients(const std::vector<Vec2> &velocities,
                                     FluxCoefficients        &c) const
  {
    for (std::size_t q = 0; q < velocities.size(); ++q)
      for (unsigned int i = 0; i < 2; ++i)
      {
        c.drift[q][i] -= drag_rate * (velocities[q][i] - gas_mean[i]);
        c.diffusion[q][i][i] += diffusion;
      }
  }
} // namespace granbath::effects
