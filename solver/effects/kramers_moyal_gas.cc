#include "kramers_moyal_gas.h"

#include <deal.II/base/parameter_handler.h>

#include <sstream>

namespace granbath::effects
{
  KramersMoyalGas::KramersMoyalGas(const EffectContext &context,
                                   const double         tail_tolerance)
      : coefficients(context.physics, context.gas),
        tail_exponent(kernels::kramers_moyal_tail_exponent(context.physics)),
        tolerance(tail_tolerance)
  {
  }

  void
  KramersMoyalGas::declare_parameters(dealii::ParameterHandler &prm)
  {
    prm.declare_entry(
        "Domain tail tolerance",
        "1e-5",
        dealii::Patterns::Double(0, 1),
        "Automatic domain (Mesh/Domain half width = 0): the share of <|V - <V>|^4> "
        "(the moment behind a2) the domain may leave out, estimated from the "
        "zero-flux radial profile of the active effects. The truncated operator has "
        "power-law tails |V - u|^-p, p = 5/(2k) + 15/4, so light intruders need wide "
        "domains (docs/effect_kramers_moyal.md has the convergence table). 0 = size "
        "from thermal speeds only, as for Gaussian models.");
  }

  std::unique_ptr<Effect<2>>
  KramersMoyalGas::create(const EffectContext &context, dealii::ParameterHandler &prm)
  {
    return std::make_unique<KramersMoyalGas>(context,
                                             prm.get_double("Domain tail tolerance"));
  }

  std::string
  KramersMoyalGas::name() const
  {
    return "kramers-moyal";
  }

  std::string
  KramersMoyalGas::summary() const
  {
    const kernels::JumpMoments<2> at_rest = coefficients({{0.0, 0.0}});
    std::ostringstream            s;
    s << "kramers-moyal gas (exact KM-2 coefficients): jump factor k = "
      << coefficients.jump_factor() << ", D2 at V = 0: (" << at_rest.D2[0][0] << ", "
      << at_rest.D2[0][1] << "; " << at_rest.D2[1][0] << ", " << at_rest.D2[1][1]
      << "), tail exponent p = " << tail_exponent
      << ", domain tail tolerance = " << tolerance;
    return s.str();
  }

  double
  KramersMoyalGas::energy_rate(const Vec2 &velocity) const
  {
    return kernels::energy_rate(velocity, coefficients(velocity));
  }

  void
  KramersMoyalGas::add_flux_coefficients(const std::vector<Vec2> &velocities,
                                         FluxCoefficients<2>     &c) const
  {
    // -d_i(D1_i P) + d_i d_j(D2_ij P) = -d_i[(D1_i - d_j D2_ij) P - D2_ij d_j P].
    for (std::size_t q = 0; q < velocities.size(); ++q)
    {
      const kernels::JumpMoments<2> m = coefficients(velocities[q]);
      for (unsigned int i = 0; i < 2; ++i)
      {
        c.drift[q][i] += m.D1[i] - m.div_D2[i];
        for (unsigned int j = 0; j < 2; ++j)
          c.diffusion[q][i][j] += m.D2[i][j];
      }
    }
  }
} // namespace granbath::effects
