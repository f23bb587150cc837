#pragma once
// Gas collisions in the Langevin (large-mass) limit, Sec. 3.2:
// \f$ J = -(\gamma_g/M)(V - u) P - (\gamma_g T_g'/M^2) \nabla_V P \f$ with
// \f$ \gamma_g = \omega_0 (1+\alpha) m \f$ and \f$ T_g' = (1+\alpha) T_g/2 \f$
// (kernels/langevin.h). A gas mean velocity u shifts the drift's centre.
#include <solver/effect.h>
#include <solver/effects/ornstein_uhlenbeck.h>

namespace granbath::effects
{
  template <int dim> class LangevinGas : public OrnsteinUhlenbeckEffect<dim>
  {
  public:
    static constexpr const char *description =
        "large-mass Ornstein-Uhlenbeck limit (Sec. 3.2)";
    /// Sets the flux: drag rate gamma_g / M, diffusion gamma_g T_g' / M^2, mean u (the
    /// gas's).
    explicit LangevinGas(const EffectContext &context);
    std::string
    name() const override;
    std::string
    summary() const override;
  };
} // namespace granbath::effects
