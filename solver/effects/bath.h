#pragma once
// Thermal bath on the intruder (Eq. langgas for i = 1):
// M dV = -gamma_b V dt + sqrt(2 gamma_b T_b) dW, i.e. the flux
// \f$ J = -(\gamma_b/M) V P - (\gamma_b T_b/M^2) \nabla_V P \f$
// (the paper's B_tr prints gamma_b T_b/M in front of the Laplacian: a misprint,
// the units need M^2; PHYSICS.md misprint 3).
#include <solver/effect.h>

namespace granbath::effects
{
  class Bath : public Effect
  {
  public:
    explicit Bath(const EffectContext &context);
    std::string
    name() const override;
    std::string
    summary() const override;
    bool
    is_ornstein_uhlenbeck() const override
    {
      return true;
    }
    double
    energy_rate(const Vec2 &velocity) const override;
    void
    add_flux_coefficients(const std::vector<Vec2> &velocities,
                          FluxCoefficients        &coefficients) const override;

  private:
    double drag_rate; ///< gamma_b / M
    double diffusion; ///< gamma_b T_b / M^2
  };
} // namespace granbath::effects
