#pragma once
// Gas-side constants of the driven granular gas (Sarracino et al., Sec. 2).
//
// Units: whatever the scene uses (the paper: m = 1, T_b = 1). Dimension d = 2
// (hard disks, the paper's simulations) or d = 3 (hard spheres; docs/physics.md,
// "Three dimensions").
//
// - Number density from the packing fraction (large N, intruder volume
//   neglected): \f$ n = \phi / (\pi r^2) \f$ (d = 2),
//   \f$ n = \phi / (\frac43\pi r^3) \f$ (d = 3).
// - Enskog pair correlation at contact, or 1 when the Enskog correction is off:
//   d = 2 the paper's "Carnahan-Starling", which is the Henderson form
//   \f$ g_2 = (1 - 7\phi/16)/(1-\phi)^2 \f$; d = 3 Carnahan-Starling
//   \f$ g_2 = (1 - \phi/2)/(1-\phi)^3 \f$. Each means something only below its
//   dimension's packing limit (packing_limit()).
// - Mean free paths \f$ l_0 = 1/(n (r+R)^{d-1}) \f$, \f$ l_0^g = 1/(n (2r)^{d-1}) \f$
//   and collision prefactors \f$ \chi = g_2/l_0 \f$, \f$ \chi_g = g_2'/l_0^g \f$
//   (same g2 formula for both pairs, as in the paper).
// - Gas temperature, any d: the positive root of \f$ T_b - T_g = A_d T_g^{3/2} \f$,
//   \f$ A_d = \chi_g (1-\alpha^2)\pi^{(d-1)/2}\sqrt m/(d\,\Gamma(d/2)\gamma_b) \f$
//   (the bath's heating balances the collisional cooling of a Gaussian gas);
//   d = 2 is the paper's Eq. (Tgas), \f$ A_2 = \chi_g\sqrt{\pi
//   m}(1-\alpha^2)/(2\gamma_b) \f$, and \f$ A_3 = 2\sqrt{\pi
//   m}(1-\alpha^2)\chi_g/(3\gamma_b) \f$.

#include <array>

namespace granbath::kernels
{
  /// The one vector and matrix types of the project in d dimensions
  /// (velocities, in the units of the caller).
  template <int dim> using Vec = std::array<double, dim>;
  template <int dim> using Mat = std::array<std::array<double, dim>, dim>;
  using Vec2                   = Vec<2>;

  /// The dimensions the kernels are written for.
  constexpr bool
  supported_dimension(const unsigned int d)
  {
    return d == 2 || d == 3;
  }

  /// The physical parameters of a scene, in the user's units.
  struct PhysicalParameters
  {
    unsigned int dimension        = 2;
    double       gas_mass         = 1.0;     ///< m
    double       gas_radius       = 0.01;    ///< r
    double       intruder_mass    = 100.0;   ///< M
    double       intruder_radius  = 0.01;    ///< R
    double       restitution      = 0.8;     ///< alpha in [0,1]
    double       packing_fraction = 0.00785; ///< phi
    double       bath_temperature = 1.0;     ///< T_b
    double       bath_drag        = 0.1;     ///< gamma_b
    /// u; in d = 2 the third component is unused and must be 0.
    Vec<3> gas_mean_velocity{{0.0, 0.0, 0.0}};
    bool   enskog_correction = true; ///< false: g2 = 1

    /// The first dim components of u.
    template <int dim>
    Vec<dim>
    gas_mean() const
    {
      Vec<dim> u{};
      for (int i = 0; i < dim; ++i)
        u[i] = gas_mean_velocity[i];
      return u;
    }
  };

  /// The packing fraction where the g2 of dimension d stops meaning anything:
  /// 2D close packing \f$ \pi/(2\sqrt3) = 0.9069 \f$ (hexagonal), 3D random close
  /// packing 0.64 (a disordered gas jams there, far below the crystal's 0.7405).
  double
  packing_limit(unsigned int dimension);

  /// \f$ n = \phi/(\pi r^2) \f$ (d = 2), \f$ \phi/(\frac43\pi r^3) \f$ (d = 3).
  double
  number_density(double packing_fraction, double gas_radius, unsigned int dimension);

  /// d = 2: \f$ g_2 = (1 - 7\phi/16)/(1-\phi)^2 \f$ (Henderson); d = 3:
  /// \f$ (1 - \phi/2)/(1-\phi)^3 \f$ (Carnahan-Starling). Throws
  /// std::domain_error outside [0, packing_limit(d)).
  double
  enskog_g2(double packing_fraction, unsigned int dimension);

  /// Positive root T_g of \f$ T_b - T_g = A_d T_g^{3/2} \f$ (header comment),
  /// bracketed in (0, T_b] and found with Boost.Math's TOMS 748 to round-off.
  /// For alpha = 1 it returns T_b exactly.
  double
  gas_temperature(double       bath_temperature,
                  double       bath_drag,
                  double       chi_g,
                  double       gas_mass,
                  double       restitution,
                  unsigned int dimension);

  /// Everything about the gas the intruder's kernels need.
  struct GasState
  {
    double n;     ///< number density
    double g2;    ///< pair correlation at contact (1 if Enskog is off)
    double l0;    ///< intruder mean free path 1/(n (r+R)^{d-1})
    double chi;   ///< g2/l0, intruder-gas collision prefactor
    double chi_g; ///< g2/l0_g, gas-gas collision prefactor
    double T_g;   ///< gas granular temperature
  };

  /// Throws std::domain_error for a dimension other than 2 or 3 or a packing
  /// fraction outside [0, packing_limit(d)).
  GasState
  gas_state(const PhysicalParameters &p);

  /// Exact jump factor of one collision, \f$ k = (1+\alpha) m/(M+m) \f$.
  double
  jump_factor(const PhysicalParameters &p);
} // namespace granbath::kernels
