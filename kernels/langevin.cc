#include "langevin.h"

#include <cmath>
#include <stdexcept>

namespace granbath::kernels
{
  LangevinTheory
  langevin_theory(const PhysicalParameters &p,
                  const GasState           &gas,
                  const bool                bath,
                  const bool                gas_collisions)
  {
    if (!bath && !gas_collisions)
      throw std::invalid_argument(
          "langevin_theory: at least one of bath and gas must act");
    LangevinTheory t{};
    t.intruder_mass = p.intruder_mass;
    t.T_g           = gas.T_g;
    t.omega0        = gas.chi * std::sqrt(2.0 * M_PI) * std::sqrt(gas.T_g / p.gas_mass);
    t.T_g_prime     = 0.5 * (1.0 + p.restitution) * gas.T_g;
    t.gamma_g = gas_collisions ? t.omega0 * (1.0 + p.restitution) * p.gas_mass : 0.0;
    t.gamma_b = bath ? p.bath_drag : 0.0;
    t.Gamma   = t.gamma_b + t.gamma_g;
    t.T_tr    = (t.gamma_b * p.bath_temperature + t.gamma_g * t.T_g_prime) / t.Gamma;
    t.D_tr    = t.T_tr / t.Gamma;
    for (unsigned int i = 0; i < 2; ++i)
      t.mean_velocity[i] = t.gamma_g * p.gas_mean_velocity[i] / t.Gamma;
    return t;
  }

  double
  langevin_autocorrelation(const LangevinTheory &theory, const double t)
  {
    return theory.T_tr / theory.intruder_mass *
           std::exp(-theory.Gamma * t / theory.intruder_mass);
  }
} // namespace granbath::kernels
