#include "kramers_moyal_gas.h"

#include <deal.II/base/parameter_handler.h>

#include <sstream>

namespace granbath::effects
{
  template <int dim>
  KramersMoyalGas<dim>::KramersMoyalGas(const EffectContext &context,
                                        const double         tail_tolerance)
      : coefficients(context.physics, context.gas),
        tail_exponent(kernels::kramers_moyal_tail_exponent(context.physics)),
        tolerance(tail_tolerance)
  {
  }

  template <int dim>
  void
  KramersMoyalGas<dim>::declare_parameters(dealii::ParameterHandler &prm)
  {
    prm.declare_entry(
        "Domain tail tolerance",
        "1e-5",
        dealii::Patterns::Double(0, 1),
        "Automatic domain (Mesh/Domain half width = 0): the share of <|V - <V>|^4> "
        "(the moment behind a2) the domain may leave out, estimated from the "
        "zero-flux radial profile of the active effects. The truncated operator has "
        "power-law tails |V - u|^-p, p = 5/(2k) + 15/4 (3D: 3/k + 9/2), so light "
        "intruders need wide domains (docs/effect_kramers_moyal.md has the convergence "
        "table). 0 = size "
        "from thermal speeds only, as for Gaussian models.");
  }

  template <int dim>
  std::unique_ptr<Effect<dim>>
  KramersMoyalGas<dim>::create(const EffectContext      &context,
                               dealii::ParameterHandler &prm)
  {
    return std::make_unique<KramersMoyalGas<dim>>(
        context, prm.get_double("Domain tail tolerance"));
  }

  template <int dim>
  std::string
  KramersMoyalGas<dim>::name() const
  {
    return "kramers-moyal";
  }

  template <int dim>
  std::string
  KramersMoyalGas<dim>::summary() const
  {
    const kernels::JumpMoments<dim> at_rest = coefficients(Vec<dim>{});
    std::ostringstream              s;
    s << "kramers-moyal gas (exact KM-2 coefficients): jump factor k = "
      << coefficients.jump_factor() << ", D2 at V = 0: (";
    for (unsigned int i = 0; i < dim; ++i)
      for (unsigned int j = 0; j < dim; ++j)
        s << at_rest.D2[i][j] << (j + 1 < dim ? ", " : i + 1 < dim ? "; " : "");
    s << "), tail exponent p = " << tail_exponent
      << ", domain tail tolerance = " << tolerance;
    return s.str();
  }

  template <int dim>
  double
  KramersMoyalGas<dim>::energy_rate(const Vec<dim> &velocity) const
  {
    return kernels::energy_rate<dim>(velocity, coefficients(velocity));
  }

  template <int dim>
  void
  KramersMoyalGas<dim>::add_flux_coefficients(const std::vector<Vec<dim>> &velocities,
                                              FluxCoefficients<dim>       &c) const
  {
    // -d_i(D1_i P) + d_i d_j(D2_ij P) = -d_i[(D1_i - d_j D2_ij) P - D2_ij d_j P].
    for (std::size_t q = 0; q < velocities.size(); ++q)
    {
      const kernels::JumpMoments<dim> m = coefficients(velocities[q]);
      for (unsigned int i = 0; i < dim; ++i)
      {
        c.drift[q][i] += m.D1[i] - m.div_D2[i];
        for (unsigned int j = 0; j < dim; ++j)
          c.diffusion[q][i][j] += m.D2[i][j];
      }
    }
  }

  template class KramersMoyalGas<2>;
  template class KramersMoyalGas<3>;
} // namespace granbath::effects
