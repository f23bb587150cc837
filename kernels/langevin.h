#pragma once
// Langevin (large-mass) limit of the intruder, Sec. 3.1-3.2 of the paper.
//
// \f$ \omega_0 = \chi\sqrt{2\pi}\sqrt{T_g/m} \f$,
// \f$ \gamma_g = \omega_0 (1+\alpha) m \f$ (Eq. gammag),
// \f$ T_g' = (1+\alpha) T_g / 2 \f$,
// \f$ \Gamma = \gamma_b + \gamma_g \f$,
// \f$ T_{tr} = (\gamma_b T_b + \gamma_g T_g')/\Gamma \f$ (Eq. Ttracer),
// \f$ D_{tr} = T_{tr}/\Gamma \f$ (Eq. diff),
// \f$ C(t) = (T_{tr}/M) e^{-\Gamma t/M} \f$ (Eq. cdit).
//
// With only some sources active (the bath and/or the gas on the intruder), the
// same Ornstein-Uhlenbeck structure holds with the inactive drag set to zero:
// bath only gives T_tr = T_b, gas only gives T_tr = T_g'. With a gas mean velocity
// u the gas drag pulls towards u, so the stationary mean is gamma_g u / Gamma.

#include "gas.h"

#include <array>

namespace granbath::kernels
{
  struct LangevinTheory
  {
    double omega0;    ///< chi sqrt(2 pi T_g/m)
    double gamma_g;   ///< granular drag omega0 (1+alpha) m (0 if the gas is off)
    double gamma_b;   ///< bath drag (0 if the bath is off)
    double Gamma;     ///< total drag
    double T_g;       ///< gas temperature
    double T_g_prime; ///< (1+alpha) T_g / 2
    double T_tr;      ///< stationary intruder temperature
    double D_tr;      ///< self-diffusion coefficient T_tr/Gamma
    double intruder_mass;
    std::array<double, 2> mean_velocity; ///< gamma_g u / Gamma

    /// Noise strength of the combined OU process, gamma_b T_b + gamma_g T_g'.
    double
    noise_strength() const
    {
      return Gamma * T_tr;
    }
    /// Relaxation time M/Gamma.
    double
    relaxation_time() const
    {
      return intruder_mass / Gamma;
    }
  };

  /// Theory for the sources that act: \p bath and/or \p gas (at least one).
  LangevinTheory
  langevin_theory(const PhysicalParameters &p,
                  const GasState           &gas,
                  bool                      bath,
                  bool                      gas_collisions);

  /// \f$ C(t) = (T_{tr}/M) e^{-\Gamma t/M} \f$.
  double
  langevin_autocorrelation(const LangevinTheory &theory, double t);
} // namespace granbath::kernels
