#include "gas.h"

#include <boost/math/tools/roots.hpp>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace granbath::kernels
{
  namespace
  {
    void
    require_supported(const unsigned int dimension, const char *who)
    {
      if (!supported_dimension(dimension))
        throw std::domain_error(std::string(who) + ": dimension " +
                                std::to_string(dimension) + " is not 2 or 3");
    }
  } // namespace

  double
  packing_limit(const unsigned int dimension)
  {
    require_supported(dimension, "packing_limit");
    return dimension == 2 ? M_PI / (2.0 * std::sqrt(3.0)) : 0.64;
  }

  double
  number_density(const double       packing_fraction,
                 const double       gas_radius,
                 const unsigned int dimension)
  {
    require_supported(dimension, "number_density");
    if (dimension == 2)
      return packing_fraction / (M_PI * gas_radius * gas_radius);
    return packing_fraction / (4.0 / 3.0 * M_PI * gas_radius * gas_radius * gas_radius);
  }

  double
  enskog_g2(const double packing_fraction, const unsigned int dimension)
  {
    if (!(packing_fraction >= 0.0 && packing_fraction < packing_limit(dimension)))
      throw std::domain_error(
          "enskog_g2: packing fraction must lie below " +
          std::string(dimension == 2 ? "2D close packing" : "3D random close packing"));
    const double one_minus = 1.0 - packing_fraction;
    if (dimension == 2)
      return (1.0 - 7.0 * packing_fraction / 16.0) / (one_minus * one_minus);
    return (1.0 - 0.5 * packing_fraction) / (one_minus * one_minus * one_minus);
  }

  double
  gas_temperature(const double       bath_temperature,
                  const double       bath_drag,
                  const double       chi_g,
                  const double       gas_mass,
                  const double       restitution,
                  const unsigned int dimension)
  {
    require_supported(dimension, "gas_temperature");
    // A_d = chi_g (1 - alpha^2) pi^{(d-1)/2} sqrt(m) / (d Gamma(d/2) gamma_b).
    const double angular = dimension == 2 ? std::sqrt(M_PI * gas_mass) / 2.0
                                          : 2.0 * std::sqrt(M_PI * gas_mass) / 3.0;
    const double a = chi_g * angular * (1.0 - restitution * restitution) / bath_drag;
    // f(T) = T + a T^{3/2} - T_b is strictly increasing for a >= 0, negative at
    // T = 0 and non-negative at T = T_b: one root in (0, T_b].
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
    const unsigned int d = p.dimension;
    require_supported(d, "gas_state");
    // (r+R)^{d-1} and (2r)^{d-1}, written out so d = 2 keeps its exact operations.
    const double contact     = p.gas_radius + p.intruder_radius;
    const double gas_contact = 2.0 * p.gas_radius;
    GasState     s{};
    s.n     = number_density(p.packing_fraction, p.gas_radius, d);
    s.g2    = p.enskog_correction ? enskog_g2(p.packing_fraction, d) : 1.0;
    s.l0    = 1.0 / (s.n * (d == 2 ? contact : contact * contact));
    s.chi   = s.g2 / s.l0;
    s.chi_g = s.g2 * s.n * (d == 2 ? gas_contact : gas_contact * gas_contact);
    s.T_g   = gas_temperature(
        p.bath_temperature, p.bath_drag, s.chi_g, p.gas_mass, p.restitution, d);
    return s;
  }

  double
  jump_factor(const PhysicalParameters &p)
  {
    return (1.0 + p.restitution) * p.gas_mass / (p.intruder_mass + p.gas_mass);
  }
} // namespace granbath::kernels
