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
    if (!supported_dimension(p.dimension))
      throw std::domain_error("langevin_theory: dimension must be 2 or 3");
    // In 3D the rate at rest doubles (pi chi E|w| against 2 chi E|w|) and the
    // drag takes (2/d) of it: d = 2 keeps the paper's expressions unchanged.
    const double rate_at_rest =
        gas.chi * std::sqrt(2.0 * M_PI) * std::sqrt(gas.T_g / p.gas_mass);
    const bool three       = p.dimension == 3;
    t.omega0               = three ? 2.0 * rate_at_rest : rate_at_rest;
    t.T_g_prime            = 0.5 * (1.0 + p.restitution) * gas.T_g;
    const double drag_rate = three ? 4.0 / 3.0 * rate_at_rest : t.omega0;
    t.gamma_g = gas_collisions ? drag_rate * (1.0 + p.restitution) * p.gas_mass : 0.0;
    t.gamma_b = bath ? p.bath_drag : 0.0;
    t.Gamma   = t.gamma_b + t.gamma_g;
    t.T_tr    = (t.gamma_b * p.bath_temperature + t.gamma_g * t.T_g_prime) / t.Gamma;
    t.D_tr    = t.T_tr / t.Gamma;
    t.mean_velocity.resize(p.dimension);
    for (unsigned int i = 0; i < p.dimension; ++i)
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
