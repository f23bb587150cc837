#pragma once
// Exact Kramers-Moyal coefficients of the intruder-gas collision operator for a
// Gaussian gas in d = 2 (Sarracino et al., Sec. 3 and Appendix, Eqs. (coefficients)
// and (results); docs/physics.md "Jump moments"). Pure functions of the physical
// parameters: no FE, no I/O. Physical units throughout.
//
// The collision process (docs/physics.md, the paper's Eq. (Wtr2d) with Eq. (colrule)):
// a gas grain of velocity v, Gaussian with mean u and variance \f$ \sigma^2 = T_g/m \f$
// per component, hits the intruder along the unit vector s at rate density \f$ \chi
// (g\cdot s)_+ p(v)\, ds\, dv \f$, \f$ g = V - v \f$, and the intruder jumps by \f$
// \Delta V = -k (g\cdot s) s \f$ with the exact \f$ k = (1+\alpha) m/(M+m) \f$ (not the
// paper's large-mass \f$(1+\alpha)\epsilon^2\f$). The paper's \f$ 1/l_0 \f$ is read as
// \f$ \chi = g_2/l_0 \f$ (docs/physics.md misprint 1).
//
// After the s-integrals (\f$ \int ds (g\cdot s)_+ = 2|g| \f$,
// \f$ \int ds (g\cdot s)_+^2 s = \frac43 |g| g \f$,
// \f$ \int ds (g\cdot s)_+^3 s s^T = \frac4{15}|g|^3 I + \frac45 |g| g g^T \f$):
//   \f$ r = 2\chi\, E|g| \f$, \f$ D^{(1)} = -\frac43 k\chi\, E[|g| g] \f$,
//   \f$ D^{(2)} = \frac{2}{15} k^2 \chi\, E[|g|^3 I + 3 |g| g g^T] \f$,
// with E the average over the gas velocity. All three depend on V only through
// \f$ c = V - u \f$. With \f$ c = |c| \f$, \f$ y = m c^2/(4T_g) = c^2/(4\sigma^2) \f$,
// \f$ u_2 = c^2/\sigma^2 = 4y \f$ and \f$ \tilde I_n(y) = e^{-y} I_n(y) \f$:
//
//  - collision rate (Sec. 3, \f$ r(V) \f$):
//    \f$ r = \chi\sqrt{\pi/2}\,\sigma\,[(2+4y)\tilde I_0 + 4y\tilde I_1] \f$;
//  - drift (Appendix, \f$ D^{(1)}_x \f$ of Eq. (results)):
//    \f$ D^{(1)} = -\frac23 k\chi\sqrt{\frac{m\pi}{2T_g}}\, c\,
//        [(c^2+3T_g/m)\tilde I_0 + (c^2+T_g/m)\tilde I_1] \f$;
//  - diffusion tensor \f$ D^{(2)} = D_\perp I + (D_\parallel - D_\perp)\hat c\hat c^T
//  \f$
//    (Appendix, \f$ D^{(2)}_{xx}, D^{(2)}_{xy} \f$ of Eq. (results), rotated to
//    \f$ \hat c \f$), \f$ K = k^2\chi\sqrt{\pi/2}\,\sigma^3 \f$:
//    \f$ D_\parallel = \frac{K}{30}[(8u_2^2+42u_2+30)\tilde I_0 +
//    (8u_2^2+26u_2-6)\tilde I_1] \f$, \f$ D_\perp =
//    \frac{K}{30}[(2u_2^2+18u_2+30)\tilde I_0 + (2u_2^2+14u_2+6)\tilde I_1] \f$.
//
// Why the scaled Bessel functions: \f$ I_n(y) \f$ overflows for y > ~700, i.e.
// already at c ~ 53 sigma; \f$ \tilde I_n \f$ (GSL's *_scaled) never does.
//
// Near c = 0 the tensor is smooth but its split into \f$ \hat c\hat c^T \f$ is not:
// we evaluate \f$ D^{(2)} = D_\perp I + b(c)\, c\, c^T \f$ with the anisotropy
// \f$ b = (D_\parallel - D_\perp)/c^2 \f$, which is entire in \f$ c^2 \f$.
// Because D2 is the Hessian of a radial potential,
// \f$ D^{(2)}_{ij} = \frac{2k^2\chi}{75}\partial_i\partial_j E|g|^5 \f$, and
// \f$ E|g|^5 \propto {}_1F_1(-\frac52;1;-x) \f$ with \f$ x = c^2/(2\sigma^2) = 2y \f$,
//   \f$ b = \frac{3}{4}\frac{K}{\sigma^2}\, {}_1F_1(-\tfrac12; 3; -x)
//         = \frac{K}{5\sigma^2}[(4y+4)\tilde I_0 + (4y+2-\tfrac{1}{2y})\tilde I_1] \f$
// (the closed form is the paper's \f$ D^{(2)}_{xy}/(c_x c_y) \f$). Forming
// \f$ D_\parallel - D_\perp \f$ by subtraction would lose a relative
// \f$ \sim 10^{-16}/y \f$ to cancellation, so b is never computed that way. The
// closed form for b has no cancellation (all terms but \f$ -\tilde I_1/(2y) \approx
// -1/4 \f$ are positive and sum to 4) but is 0/0 at y = 0, so below
// internal::anisotropy_series_switch we sum the hypergeometric series instead
// (its terms after the first alternate and shrink). Both are measured in the unit
// test to agree with a long-double reference to < 1e-15 on either side.
//
// Divergence of D2 (the flux form of the Fokker-Planck operator needs it): for
// \f$ D^{(2)} = a(c) I + b(c)\, c c^T \f$ in 2D,
//   \f$ \partial_j D^{(2)}_{ij} = [a'(c)/c + b'(c)\,c + 3b]\, c_i \f$.
// The Hessian structure gives \f$ a' = D_\perp' = (D_\parallel - D_\perp)/c = b c \f$;
// differentiating with \f$ \tilde I_0' = \tilde I_1 - \tilde I_0 \f$ and
// \f$ \tilde I_1' = \tilde I_0 - \tilde I_1 - \tilde I_1/y \f$, all 1/y terms cancel:
//   \f$ \partial_j D^{(2)}_{ij}
//        = \frac{K}{\sigma^2}[(4y+3)\tilde I_0 + (4y+1)\tilde I_1]\, c_i
//        = -\tfrac32 k\, D^{(1)}_i \f$.
// The last identity is exact in 2D,
//   \f$ \partial_j(|g|^3\delta_{ij} + 3|g|g_ig_j) = 15|g|g_i \f$,
// so no series is needed for the divergence.

#include "gas.h"

#include <array>

namespace granbath::kernels
{
  using Mat2 = Mat<2>;

  /// The jump moments at one intruder velocity, Eq. (coefficients) with n = 1, 2.
  template <int dim> struct JumpMoments
  {
    using Vector = Vec<dim>;

    double   rate;   ///< \f$ r(V) = \int W(V'|V) dV' \f$
    Vec<dim> D1;     ///< \f$ \int (V'-V) W dV' \f$
    Mat<dim> D2;     ///< \f$ \frac12 \int (V'-V)(V'-V)^T W dV' \f$ (the paper's 1/n!)
    Vec<dim> div_D2; ///< \f$ \partial_j D^{(2)}_{ij} \f$, analytic
  };

  /// Exact collision rate and first two Kramers-Moyal coefficients of the
  /// intruder in a Gaussian gas, for all masses M: d = 2 (hard disks, below) and
  /// d = 3 (hard spheres, further down).
  template <int dim> class KramersMoyalCoefficients;

  /// Exact (Gaussian gas, d = 2) collision rate and first two Kramers-Moyal
  /// coefficients of the intruder, for all masses M (no large-mass expansion).
  template <> class KramersMoyalCoefficients<2>
  {
  public:
    /// Requires p.dimension == 2 and gas.T_g > 0.
    KramersMoyalCoefficients(const PhysicalParameters &p, const GasState &gas);

    /// \f$ r(V) = \chi\sqrt{\pi/2}\,\sigma\,[(2+4y)\tilde I_0 + 4y\tilde I_1] \f$.
    double
    collision_rate(const Vec2 &V) const;

    /// All moments at V (physical units; the gas mean is p.gas_mean_velocity).
    JumpMoments<2>
    operator()(const Vec2 &V) const;

    /// \f$ k = (1+\alpha) m/(M+m) \f$, exact.
    double
    jump_factor() const;

    /// Radial drift at \f$ c = |V-u| \ge 0 \f$: \f$ D^{(1)} = \f$ drift_radial(c)
    /// \f$ \hat c \f$, i.e. \f$ -\frac23 k\chi\sqrt{\pi/2}\,\sigma\, c\,
    /// [(4y+3)\tilde I_0 + (4y+1)\tilde I_1] \f$ (negative: the gas brakes).
    double
    drift_radial(double c) const;

    /// \f$ D_\parallel(c) \f$, the eigenvalue of D2 along \f$ \hat c \f$.
    double
    diffusion_parallel(double c) const;

    /// \f$ D_\perp(c) \f$, the eigenvalue of D2 across \f$ \hat c \f$.
    double
    diffusion_perpendicular(double c) const;

    /// \f$ b(c) = (D_\parallel - D_\perp)/c^2 \f$, finite at c = 0 where it is
    /// \f$ \frac34 K/\sigma^2 \f$; series below the switch, closed form above.
    double
    diffusion_anisotropy(double c) const;

  private:
    Vec2   u;           ///< gas mean velocity
    double sigma;       ///< sqrt(T_g/m)
    double k;           ///< jump factor
    double rate_scale;  ///< chi sqrt(pi/2) sigma
    double drift_scale; ///< (2/3) k chi sqrt(pi/2) sigma
    double diff_scale;  ///< K = k^2 chi sqrt(pi/2) sigma^3
  };

  /// Exact (Gaussian gas, d = 3: hard spheres) collision rate and first two
  /// Kramers-Moyal coefficients of the intruder, for all masses M
  /// (docs/physics.md, "Three dimensions").
  ///
  /// The sphere integrals are \f$ \int ds (g\cdot s)_+ = \pi|g| \f$,
  /// \f$ \int ds (g\cdot s)_+^2 s = \frac\pi2 |g| g \f$ and
  /// \f$ \int ds (g\cdot s)_+^3 s s^T = \frac\pi{12}(|g|^3 I + 3|g| g g^T) \f$, so
  ///   \f$ r = \pi\chi E|g| \f$, \f$ D^{(1)} = -\frac\pi2 k\chi E[|g| g]
  ///        = -\frac\pi6 k\chi\nabla E|g|^3 \f$,
  ///   \f$ D^{(2)} = \frac{\pi}{120} k^2\chi\, \nabla\nabla E|g|^5 \f$,
  /// with E the average over the gas velocity. With \f$ u = |V - u_{gas}|/\sigma
  /// \f$ the averages are the non-central moments \f$ \sigma^n E_n(u) \f$ of a 3D
  /// standard normal, \f$ E_n(u) = C_n\, {}_1F_1(-\frac n2; \frac32; -\frac{u^2}2)
  /// \f$, \f$ C_n = 2^{n/2}\Gamma(\frac{n+3}2)/\Gamma(\frac32) \f$. Hence
  ///   \f$ r = \pi\chi\sigma E_1 \f$,
  ///   \f$ D^{(1)} = -\frac\pi2 k\chi\sigma \frac{E_3'(u)}{3u}\, c \f$,
  ///   \f$ D_\perp = \frac\pi{120}k^2\chi\sigma^3 \frac{E_5'(u)}{u} \f$,
  ///   \f$ D^{(2)} = D_\perp I + b\, c c^T \f$,
  ///   \f$ b = \frac{D_\parallel - D_\perp}{c^2} = \frac\pi{120}k^2\chi\sigma
  ///        \frac{1}{u}\frac{d}{du}\frac{E_5'}{u} \f$,
  /// and, since \f$ \nabla^2 |g|^5 = 30|g|^3 \f$ in 3D,
  ///   \f$ \partial_j D^{(2)}_{ij} = \frac\pi4 k^2\chi\nabla E|g|^3 = -\frac32 k
  ///   D^{(1)}_i \f$, the same identity as in 2D.
  ///
  /// Evaluation. Every shape above is a multiple of one
  /// \f$ {}_1F_1(a; b; -x) \f$, \f$ x = u^2/2 \f$ (\f$ \frac{d}{dx}{}_1F_1(a;b;-x) =
  /// -\frac ab {}_1F_1(a+1;b+1;-x) \f$): \f$ E_3'/(3u) = \frac{C_3}3 {}_1F_1(-\frac12;
  /// \frac52; -x) \f$, \f$ E_5'/u = \frac{5C_5}3 {}_1F_1(-\frac32; \frac52; -x) \f$,
  /// \f$ \frac1u\frac{d}{du}\frac{E_5'}u = C_5\, {}_1F_1(-\frac12; \frac72; -x) \f$.
  /// For \f$ u \le \f$ internal::hard_sphere_series_switch they are summed in
  /// Kummer's form \f$ e^{-x}{}_1F_1(b-a; b; x) \f$, whose terms are all positive
  /// (no cancellation, however small u); above it the closed forms in erf and
  /// exp, whose 1/u^n terms would cancel catastrophically as u -> 0 but are
  /// harmless there.
  template <> class KramersMoyalCoefficients<3>
  {
  public:
    /// Requires p.dimension == 3, gas.T_g > 0 and p.gas_mass > 0.
    KramersMoyalCoefficients(const PhysicalParameters &p, const GasState &gas);

    /// \f$ r(V) = \pi\chi\sigma E_1(u) \f$.
    double
    collision_rate(const Vec<3> &V) const;

    /// All moments at V (physical units; the gas mean is p.gas_mean<3>()).
    JumpMoments<3>
    operator()(const Vec<3> &V) const;

    /// \f$ k = (1+\alpha) m/(M+m) \f$, exact.
    double
    jump_factor() const;

    /// \f$ D^{(1)} = \f$ drift_radial(c) \f$ \hat c \f$ at \f$ c = |V - u| \ge 0 \f$
    /// (negative: the gas brakes).
    double
    drift_radial(double c) const;

    /// \f$ D_\parallel(c) \f$, the eigenvalue of D2 along \f$ \hat c \f$.
    double
    diffusion_parallel(double c) const;

    /// \f$ D_\perp(c) \f$, the (double) eigenvalue of D2 across \f$ \hat c \f$.
    double
    diffusion_perpendicular(double c) const;

    /// \f$ b(c) = (D_\parallel - D_\perp)/c^2 \f$, finite at c = 0.
    double
    diffusion_anisotropy(double c) const;

  private:
    /// The three shapes at \f$ u = c/\sigma \f$: \f$ E_3'/(3u) \f$, \f$ E_5'/u \f$
    /// and \f$ \frac1u\frac{d}{du}(E_5'/u) \f$.
    std::array<double, 3>
    shapes(double u) const;

    Vec<3> u_gas;       ///< gas mean velocity
    double sigma;       ///< sqrt(T_g/m)
    double k;           ///< jump factor
    double rate_scale;  ///< pi chi sigma
    double drift_scale; ///< (pi/2) k chi sigma
    double diff_scale;  ///< (pi/120) k^2 chi sigma^3
  };

  /// The contribution of a jump process to d<|V|^2>/dt at velocity V:
  /// \f$ \int |V'|^2 L[\delta_V] dV' = 2 V\cdot D^{(1)} + 2\,\mathrm{tr} D^{(2)} \f$
  /// (docs/physics.md, energy balance), from the jump moments \p m at V.
  template <int dim>
  double
  energy_rate(const typename JumpMoments<dim>::Vector &V, const JumpMoments<dim> &m)
  {
    double v_dot_drift = 0, trace = 0;
    for (int i = 0; i < dim; ++i)
    {
      v_dot_drift += V[i] * m.D1[i];
      trace += m.D2[i][i];
    }
    return 2.0 * v_dot_drift + 2.0 * trace;
  }

  /// Large-|V| exponent of the stationary radial density of the KM-2 truncated
  /// Fokker-Planck operator (gas coefficients above plus the bath), u = 0,
  /// \f$ P(c) \sim c^{-p} \f$ with \f$ p = \frac{5}{2k} + \frac{15}{4} \f$.
  ///
  /// Zero radial flux (the only regular stationary state in 2D) gives
  ///   \f$ \frac{d\ln P}{dc} = \frac{D^{(1)}_r - (\partial_jD^{(2)}_{ij})_r
  ///        - (\gamma_b/M) c}{D_\parallel + \gamma_b T_b/M^2} \f$,
  /// with \f$ (\partial_jD^{(2)}_{ij})_r = D_\parallel' + (D_\parallel - D_\perp)/c
  ///   = -\frac32 k D^{(1)}_r \f$.
  /// For \f$ c \gg \sigma \f$: \f$ D^{(1)}_r \simeq -\frac43 k\chi c^2 \f$ and
  /// \f$ D_\parallel \simeq \frac{8}{15}k^2\chi c^3 \f$, so
  /// \f$ c\, d\ln P/dc \to -\frac{15}{8}(\frac{4}{3k} + 2) = -p \f$.
  /// The bath drops out of the exponent: its drag adds
  /// \f$ -\frac{15\gamma_b}{8Mk^2\chi}\frac1c \f$ to the local log-log slope (a
  /// 1/c term in ln P, so only the prefactor changes) and its noise is O(c^{-3})
  /// relative; the gas's own next order adds \f$ +\frac{9p}{4}\sigma^2/c^2 \f$.
  /// The same p should hold for u != 0 (the tail sees \f$ |V - u| \f$), but only
  /// the radial u = 0 case is derived and tested.
  /// p > 5 always (k < 2), but for M ~ m it is small (p = 6.25 at M = m, alpha =
  /// 1): the truncated operator has a power-law tail where the master equation's
  /// stationary state is Maxwellian (alpha = 1, or the gas alone).
  /// In d = 3 the same zero-flux argument, with \f$ D^{(1)}_r \simeq -\frac\pi2
  /// k\chi c^2 \f$, \f$ D_\parallel \simeq \frac\pi6 k^2\chi c^3 \f$ and the same
  /// \f$ (\partial_jD^{(2)}_{ij})_r = -\frac32 k D^{(1)}_r \f$, gives
  /// \f$ p = \frac3k + \frac92 \f$.
  double
  kramers_moyal_tail_exponent(const PhysicalParameters &p);

  namespace internal
  {
    /// Below this u = |V - u_gas|/sigma the hard-sphere shapes are summed as
    /// Kummer series (at most ~40 positive terms), above it the closed forms
    /// are used (their worst cancellation there costs under one digit).
    constexpr double hard_sphere_series_switch = 3.0;

    /// $ {}_1F_1(a; b; -x) = e^{-x}\sum_n rac{(b-a)_n}{(b)_n n!} x^n $ for
    /// b > a, x >= 0: Kummer's transformation, every term positive.
    double
    kummer_negative_argument(double a, double b, double x);

    /// The non-central moments $ E_n(u) = E|z + u e|^n $ of a 3D standard
    /// normal z, n = 1, 3, 5, by the series (any u >= 0; for the tests).
    double
    hard_sphere_moment_series(unsigned int n, double u);

    /// The same from the closed forms in erf and exp (u > 0; for the tests).
    double
    hard_sphere_moment_closed_form(unsigned int n, double u);

    /// Below this y the anisotropy shape is summed as a series, above it the
    /// closed form is used. Both are accurate to a few ulp on either side (the
    /// unit test measures it); the switch only has to keep the closed form away
    /// from y -> 0 and the series' term count small (16 terms at the switch).
    constexpr double anisotropy_series_switch = 0.5;

    /// \f$ \tilde I_0(y), \tilde I_1(y) \f$: GSL's scaled functions for
    /// y >= 1e-3, the power series below (GSL's I1_scaled drops the e^{-y} factor
    /// for y < 4e-8 and raises an underflow error for y < 2 DBL_MIN).
    std::array<double, 2>
    scaled_bessel_i0_i1(double y);

    /// \f$ {}_1F_1(-\frac12; 3; -2y) = \sum_n \frac{(-1/2)_n}{(3)_n n!}(-2y)^n \f$,
    /// summed to round-off (for small and moderate y).
    double
    anisotropy_shape_series(double y);

    /// The same function from the Bessel closed form,
    /// \f$ \frac{4}{15}[(4y+4)\tilde I_0 + (4y+2-\frac{1}{2y})\tilde I_1] \f$, y > 0.
    double
    anisotropy_shape_closed_form(double y);
  } // namespace internal
} // namespace granbath::kernels
