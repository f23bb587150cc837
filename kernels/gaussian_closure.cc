#include "gaussian_closure.h"

#include <boost/math/tools/roots.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace granbath::kernels
{
  namespace
  {
    /// The closure's terms: F = bath + collisions, and dF/dT.
    struct Terms
    {
      double F, dF_dT;
    };

    Terms
    terms(const PhysicalParameters &p,
          const GasState           &gas,
          const bool                bath,
          const bool                gas_collisions,
          const double              T)
    {
      const double M = p.intruder_mass, m = p.gas_mass, alpha = p.restitution;
      Terms        t{0, 0};
      if (bath)
      {
        t.F     = -2 * p.bath_drag / M * (T - p.bath_temperature);
        t.dF_dT = -2 * p.bath_drag / M;
      }
      if (gas_collisions)
      {
        const double k      = jump_factor(p);
        const double sigma2 = T / M + gas.T_g / m;
        // The hard-sphere average over both Maxwellians carries 4/3 of the
        // hard-disk one (the (2/d) omega0 of the Langevin drag).
        const double shape = p.dimension == 3 ? 4.0 / 3.0 : 1.0;
        const double A =
            shape * gas.chi * std::sqrt(2 * M_PI) * k * M * std::sqrt(sigma2) / (M + m);
        const double c       = 2 + (1 - alpha) * m / M;
        const double balance = c * T - (1 + alpha) * gas.T_g;
        // dA/dT = A / (2 M sigma_g^2).
        t.F -= A * balance;
        t.dF_dT -= A * c + A / (2 * M * sigma2) * balance;
      }
      return t;
    }
  } // namespace

  double
  gaussian_closure_rate_of_change(const PhysicalParameters &p,
                                  const GasState           &gas,
                                  const bool                bath,
                                  const bool                gas_collisions,
                                  const double              T)
  {
    return terms(p, gas, bath, gas_collisions, T).F;
  }

  GaussianClosure
  gaussian_closure(const PhysicalParameters &p,
                   const GasState           &gas,
                   const bool                bath,
                   const bool                gas_collisions)
  {
    if (!bath && !gas_collisions)
      throw std::invalid_argument(
          "gaussian_closure: at least one of bath and gas must act");
    if (!supported_dimension(p.dimension))
      throw std::invalid_argument("gaussian_closure: dimension must be 2 or 3");
    for (const double u : p.gas_mean_velocity)
      if (u != 0)
        throw std::invalid_argument("gaussian_closure: the gas must be at rest");
    // F > 0 at T = 0 and F <= 0 at the larger of the two sources' own
    // temperatures: the root lies between.
    const double c = 2 + (1 - p.restitution) * p.gas_mass / p.intruder_mass;
    const double upper =
        std::max(bath ? p.bath_temperature : 0.0,
                 gas_collisions ? (1 + p.restitution) * gas.T_g / c : 0.0);
    const auto F = [&](const double T)
    { return terms(p, gas, bath, gas_collisions, T).F; };
    // F(upper) is 0 where one source acts alone (the exact no-bath or
    // bath-only temperature), and its round-off can take either sign: a
    // positive value there is the root, not a bracket toms748 accepts (the
    // no-bath draw M = 2.2, alpha = 0.05, phi = 0.48 of the long sweep).
    double T = upper;
    if (F(upper) < 0)
    {
      std::uintmax_t max_iter = 200;
      const auto     r        = boost::math::tools::toms748_solve(
          F, 0.0, upper, boost::math::tools::eps_tolerance<double>(52), max_iter);
      T = 0.5 * (r.first + r.second);
    }
    return {T, -terms(p, gas, bath, gas_collisions, T).dF_dT};
  }
} // namespace granbath::kernels
