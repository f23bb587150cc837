#pragma once
// The intruder's temperature in the Gaussian closure of the master equation
// (docs/theory.md, "Gaussian closure"): P(V, t) taken Maxwellian at T(t),
// the hard-disk collisions averaged exactly over it and over the Gaussian gas,
// which closes the energy balance into one equation
//
// \f[ \frac{dT}{dt} = F(T) = -\frac{2\gamma_b}{M}(T - T_b)
//      - A(T)\left[\left(2 + (1-\alpha)\frac{m}{M}\right) T - (1+\alpha) T_g\right],
//      \f]
// \f[ A(T) = s_d\,\chi\sqrt{2\pi}\,\frac{k M \sigma_g}{M + m}, \quad
//      \sigma_g^2 = \frac{T}{M} + \frac{T_g}{m}, \quad k = \frac{(1+\alpha) m}{M+m}.
//      \f]
// with \f$ s_2 = 1 \f$ (hard disks) and \f$ s_3 = 4/3 \f$ (hard spheres; the same
// equation as docs/physics.md's d = 3 form). Assumptions: P Maxwellian at every
// time (true of the stationary state without the bath or at alpha = 1, not of a
// transient), a gas at rest.
//
// Its root is the closure's stationary temperature and -F'(T) at the root
// the rate at which T relaxes to it. Exact without the bath (the
// stationary state is then Maxwellian: T = (1+alpha) M T_g/(2M + (1-alpha) m))
// and for alpha = 1 (T = T_b); for M >> m it becomes the Langevin limit (rate
// 2 Gamma/M). At finite M it differs from the Langevin limit at O(m/M):
// at the paper's M = 2 the temperature relaxes at 1.21 Gamma/M, not 2.
// d = 2 or 3, gas at rest (u = 0).
#include "gas.h"

namespace granbath::kernels
{
  struct GaussianClosure
  {
    double T_tr;             ///< root of F: the closure's stationary temperature
    double temperature_rate; ///< -F'(T_tr): T - T_tr ~ exp(-rate t) at late times
  };

  /// F(T) of the closure for the sources that act (\p bath, \p gas_collisions).
  double
  gaussian_closure_rate_of_change(const PhysicalParameters &p,
                                  const GasState           &gas,
                                  bool                      bath,
                                  bool                      gas_collisions,
                                  double                    T);

  /// The root of F and the relaxation rate there. Throws std::invalid_argument
  /// for a moving gas (u != 0) or when neither source acts.
  GaussianClosure
  gaussian_closure(const PhysicalParameters &p,
                   const GasState           &gas,
                   bool                      bath,
                   bool                      gas_collisions);
} // namespace granbath::kernels
