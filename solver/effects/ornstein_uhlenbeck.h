#pragma once
// The Ornstein-Uhlenbeck flux that the bath and the Langevin gas both are:
// \f$ J = -\gamma (V - u) P - D \nabla_V P \f$, drift rate \f$ \gamma \f$,
// diffusion \f$ D \f$ (isotropic, constant), mean \f$ u \f$, in d dimensions.
// Its contribution to d<|V|^2>/dt at V (Effect::energy_rate) is
// \f$ 2 V \cdot A + 2 \mathrm{tr} B = -2 \gamma V \cdot (V - u) + 2 d D \f$.
// The bath is the case u = 0 (gamma = gamma_b/M, D = gamma_b T_b/M^2), the
// Langevin gas gamma = gamma_g/M, D = gamma_g T_g'/M^2 with the gas mean u
// (docs/theory.md, "The Fokker-Planck operators").
#include <solver/effect.h>

#include <vector>

namespace granbath::effects
{
  template <int dim> struct OrnsteinUhlenbeck
  {
    double   drag_rate = 0; ///< gamma (1/time)
    double   diffusion = 0; ///< D (velocity^2/time)
    Vec<dim> mean{};        ///< u

    double
    energy_rate(const Vec<dim> &velocity) const
    {
      double v_dot_c = 0;
      for (unsigned int i = 0; i < dim; ++i)
        v_dot_c += velocity[i] * (velocity[i] - mean[i]);
      return -2.0 * drag_rate * v_dot_c + 2.0 * dim * diffusion;
    }

    void
    add_flux_coefficients(const std::vector<Vec<dim>> &velocities,
                          FluxCoefficients<dim>       &c) const
    {
      for (std::size_t q = 0; q < velocities.size(); ++q)
        for (unsigned int i = 0; i < dim; ++i)
        {
          c.drift[q][i] -= drag_rate * (velocities[q][i] - mean[i]);
          c.diffusion[q][i][i] += diffusion;
        }
    }
  };

  /// An effect that is an Ornstein-Uhlenbeck flux (the bath, the Langevin
  /// gas): its properties, energy rate and flux coefficients are the flux's;
  /// a derived effect sets \p flux and names itself.
  template <int dim> class OrnsteinUhlenbeckEffect : public Effect<dim>
  {
  public:
    EffectProperties
    properties() const override
    {
      EffectProperties p;
      p.ornstein_uhlenbeck = true;
      p.has_fluxes         = true;
      return p;
    }
    double
    energy_rate(const Vec<dim> &velocity) const override
    {
      return flux.energy_rate(velocity);
    }
    void
    add_flux_coefficients(const std::vector<Vec<dim>> &velocities,
                          FluxCoefficients<dim>       &coefficients) const override
    {
      flux.add_flux_coefficients(velocities, coefficients);
    }

  protected:
    OrnsteinUhlenbeck<dim> flux;
  };
} // namespace granbath::effects
