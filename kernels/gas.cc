#include "gas.h"

#include <boost/math/tools/roots.hpp>

#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace granbath::kernels
{
  double
  number_density(const double packing_fraction, const double gas_radius)
  {
    return packing_fraction / (M_PI * gas_radius * gas_radius);
  }

  double
  enskog_g2(const double packing_fraction)
  {
    if (!(packing_fraction >= 0.0 && packing_fraction < 1.0))
      throw std::domain_error("enskog_g2: packing fraction must be in [0,1)");
    const double one_minus = 1.0 - packing_fraction;
    return (1.0 - 7.0 * packing_fraction / 16.0) / (one_minus * one_minus);
  }

  double
  gas_temperature(const double bath_temperature,
                  const double bath_drag,
                  const double chi_g,
                  const double gas_mass,
                  const double restitution)
  {
    // f(T) = T + a T^{3/2} - T_b is strictly increasing for a >= 0, negative at
    // T = 0 and non-negative at T = T_b: one root in (0, T_b].
    const double a = chi_g * std::sqrt(M_PI * gas_mass) *
                     (1.0 - restitution * restitution) / (2.0 * bath_drag);
    if (a == 0.0)
      return bath_temperature;
    const auto f = [&](const double T)
    { return T + a * T * std::sqrt(T) - bath_temperature; };
    std::uintmax_t max_iter = 200;
    const auto     tol      = boost::math::tools::eps_tolerance<double>(52);
    const auto [lo, hi] =
        boost::math::tools::toms748_solve(f, 0.0, bath_temperature, tol, max_iter);
    // Pick the end of the final bracket with the smaller residual.
    return std::abs(f(lo)) <= std::abs(f(hi)) ? lo : hi;
  }

  GasState
  gas_state(const PhysicalParameters &p)
  {
    GasState s{};
    s.n     = number_density(p.packing_fraction, p.gas_radius);
    s.g2    = p.enskog_correction ? enskog_g2(p.packing_fraction) : 1.0;
    s.l0    = 1.0 / (s.n * (p.gas_radius + p.intruder_radius));
    s.chi   = s.g2 / s.l0;
    s.chi_g = s.g2 * s.n * (2.0 * p.gas_radius);
    s.T_g   = gas_temperature(
        p.bath_temperature, p.bath_drag, s.chi_g, p.gas_mass, p.restitution);
    return s;
  }

  double
  jump_factor(const PhysicalParameters &p)
  {
    return (1.0 + p.restitution) * p.gas_mass / (p.intruder_mass + p.gas_mass);
  }
} // namespace granbath::kernels
