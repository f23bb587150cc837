#pragma once
// Thermal bath on the intruder (Eq. langgas for i = 1):
// M dV = -gamma_b V dt + sqrt(2 gamma_b T_b) dW, i.e. the flux
// \f$ J = -(\gamma_b/M) V P - (\gamma_b T_b/M^2) \nabla_V P \f$
// (the paper's B_tr prints gamma_b T_b/M in front of the Laplacian: a misprint,
// the units need M^2; docs/physics.md misprint 3).
#include <solver/effect.h>
#include <solver/effects/ornstein_uhlenbeck.h>

namespace granbath::effects
{
  template <int dim> class Bath : public OrnsteinUhlenbeckEffect<dim>
  {
  public:
    static constexpr const char *description =
        "thermal bath on the intruder: drag gamma_b, temperature T_b";
    /// Sets the flux: drag rate gamma_b / M, diffusion gamma_b T_b / M^2, mean 0.
    explicit Bath(const EffectContext &context);
    std::string
    name() const override;
    std::string
    summary() const override;
  };
} // namespace granbath::effects
