#pragma once
// Gas-side constants of the driven granular gas (Sarracino et al., Sec. 2).
//
// Units: whatever the scene uses (the paper: m = 1, T_b = 1). Two dimensions.
//
// - Number density from the packing fraction (large N, intruder area neglected):
//   \f$ n = \phi / (\pi r^2) \f$.
// - Enskog pair correlation at contact (the paper's "Carnahan-Starling"; it is the
//   2D Henderson form): \f$ g_2 = (1 - 7\phi/16)/(1-\phi)^2 \f$, or 1 when the
//   Enskog correction is off.
// - Mean free paths \f$ l_0 = 1/(n (r+R)^{d-1}) \f$, \f$ l_0^g = 1/(n (2r)^{d-1}) \f$
//   and collision prefactors \f$ \chi = g_2/l_0 \f$, \f$ \chi_g = g_2'/l_0^g \f$
//   (same g2 formula for both pairs, as in the paper).
// - Gas temperature, Eq. (Tgas): the positive root of
//   \f$ T_g = T_b - \chi_g \sqrt{\pi m}(1-\alpha^2) T_g^{3/2} / (2\gamma_b) \f$.

#include <array>

namespace granbath::kernels
{
  /// The one vector and matrix types of the project in d dimensions
  /// (velocities, in the units of the caller).
  template <int dim> using Vec = std::array<double, dim>;
  template <int dim> using Mat = std::array<std::array<double, dim>, dim>;
  using Vec2                   = Vec<2>;

  /// The physical parameters of a scene, in the user's units.
  struct PhysicalParameters
  {
    unsigned int dimension        = 2;
    double       gas_mass         = 1.0;        ///< m
    double       gas_radius       = 0.01;       ///< r
    double       intruder_mass    = 100.0;      ///< M
    double       intruder_radius  = 0.01;       ///< R
    double       restitution      = 0.8;        ///< alpha in [0,1]
    double       packing_fraction = 0.00785;    ///< phi
    double       bath_temperature = 1.0;        ///< T_b
    double       bath_drag        = 0.1;        ///< gamma_b
    Vec2         gas_mean_velocity{{0.0, 0.0}}; ///< u
    bool         enskog_correction = true;      ///< false: g2 = 1
  };

  /// \f$ n = \phi/(\pi r^2) \f$.
  double
  number_density(double packing_fraction, double gas_radius);

  /// \f$ g_2 = (1 - 7\phi/16)/(1-\phi)^2 \f$ (2D Henderson), requires phi < 1.
  double
  enskog_g2(double packing_fraction);

  /// Positive root T_g of Eq. (Tgas), bracketed in (0, T_b] and found with
  /// Boost.Math's TOMS 748 to round-off. For alpha = 1 it returns T_b exactly.
  double
  gas_temperature(double bath_temperature,
                  double bath_drag,
                  double chi_g,
                  double gas_mass,
                  double restitution);

  /// Everything about the gas the intruder's kernels need.
  struct GasState
  {
    double n;     ///< number density
    double g2;    ///< pair correlation at contact (1 if Enskog is off)
    double l0;    ///< intruder mean free path 1/(n (r+R))
    double chi;   ///< g2/l0, intruder-gas collision prefactor
    double chi_g; ///< g2/l0_g, gas-gas collision prefactor
    double T_g;   ///< gas granular temperature
  };

  GasState
  gas_state(const PhysicalParameters &p);

  /// Exact jump factor of one collision, \f$ k = (1+\alpha) m/(M+m) \f$.
  double
  jump_factor(const PhysicalParameters &p);
} // namespace granbath::kernels
