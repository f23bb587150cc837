#pragma once
// Langevin (large-mass) limit of the intruder, Sec. 3.1-3.2 of the paper, in
// d = 2 or 3 (docs/physics.md, "Three dimensions").
//
// \f$ \omega_0 \f$ is the collision rate of an intruder at rest:
// \f$ \chi\sqrt{2\pi}\sqrt{T_g/m} \f$ (d = 2), \f$ 2\chi\sqrt{2\pi}\sqrt{T_g/m} \f$
// (d = 3); the gas drag is \f$ \gamma_g = \frac2d\omega_0 (1+\alpha) m \f$ (the
// paper's Eq. gammag for d = 2; d = 3: \f$ \frac43(1+\alpha) m\chi\sqrt{2\pi T_g/m}
// \f$). Everything below holds per component in any d:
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

#include <vector>

namespace granbath::kernels
{
  struct LangevinTheory
  {
    double omega0;    ///< collision rate at V = 0 (header comment)
    double gamma_g;   ///< granular drag (2/d) omega0 (1+alpha) m (0 if the gas is off)
    double gamma_b;   ///< bath drag (0 if the bath is off)
    double Gamma;     ///< total drag
    double T_g;       ///< gas temperature
    double T_g_prime; ///< (1+alpha) T_g / 2
    double T_tr;      ///< stationary intruder temperature
    double D_tr;      ///< self-diffusion coefficient T_tr/Gamma
    double intruder_mass;
    std::vector<double> mean_velocity; ///< gamma_g u / Gamma, d components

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
