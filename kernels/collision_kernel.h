#pragma once
// The full linear-Boltzmann collision kernel of the intruder in a Gaussian gas:
// the transition rate density W(V -> V + D) of the master equation whose
// zeroth, first and half second moments are r, D1 and D2 of kramers_moyal.h.
// Pure functions of the physical parameters: no FE, no I/O. Physical units.
// This comment derives the d = 2 kernel; the d = 3 one (CollisionKernel<3>,
// kernels/collision_kernel_3d.cc) is derived at its class below.
//
// The collision process (docs/physics.md, as in kramers_moyal.h): a gas grain of
// velocity v, Gaussian with mean u and variance \f$ \sigma^2 = T_g/m \f$ per
// component, hits the intruder along the unit vector s at rate density
// \f$ \chi (g\cdot s)_+ p(v)\, ds\, dv \f$, \f$ g = V - v \f$, and the intruder
// jumps by \f$ D = -k (g\cdot s) s \f$ with the exact \f$ k = (1+\alpha) m/(M+m) \f$.
//
// Derivation. A jump is \f$ D = -k a s \f$ with \f$ a = g\cdot s > 0 \f$, so s and a
// are fixed by D: \f$ s = -\hat D \f$, \f$ a = q/k \f$, \f$ q = |D| \f$. At fixed s
// only the component \f$ v\cdot s = V\cdot s - a \f$ of the gas velocity matters;
// integrating the Gaussian over the other component leaves the 1D Gaussian
// \f$ p_1(v\cdot s) = e^{-(v\cdot s - u\cdot s)^2/(2\sigma^2)}/(\sqrt{2\pi}\sigma) \f$,
// i.e. the rate density \f$ \chi\, a\, p_1(V\cdot s - a)\, da\, ds \f$. In polar jump
// coordinates \f$ d^2D = q\, dq\, d\theta = k^2 a\, da\, ds \f$, so the factor a
// cancels and, with \f$ c = V - u \f$,
//   \f$ W(V \to V + D) = \frac{\chi}{k^2\sqrt{2\pi}\,\sigma}
//       \exp\left(-\frac{(c\cdot\hat D + q/k)^2}{2\sigma^2}\right) \f$
// (\f$ (c\cdot D + q^2/k)^2/q^2 \f$ in the spec's form; written with \f$ \hat D \f$
// there is no 0/0 as q -> 0). W depends on V only through c.
//
// Properties.
//  - Bounded by \f$ W_{max} = \chi/(k^2\sqrt{2\pi}\sigma) \f$ for every V and D.
//  - Not continuous at D = 0: \f$ W \to W_{max} e^{-(c\cdot\hat D)^2/(2\sigma^2)} \f$
//    depends on the direction of approach. D = 0 itself is a point of measure
//    zero; rate_density() returns the average over directions there,
//    \f$ W_{max}\, e^{-y} I_0(y) \f$ with \f$ y = |c|^2/(4\sigma^2) \f$ (from
//    \f$ \cos^2\theta = (1 + \cos 2\theta)/2 \f$), so that a quadrature node at
//    D = 0 sees the value a small circle around it integrates to.
//  - It does not decay uniformly in V: the exponent vanishes on the whole circle
//    \f$ q = -k\, c\cdot\hat D \f$ (jumps \f$ D = -k (c\cdot s) s \f$ of a grain at
//    rest in the gas frame), whose far point is the head-on jump D = -k c. A fast
//    intruder jumps as far as k|c|; away from that circle W falls off like a
//    Gaussian of width \f$ k\sigma \f$ in q.
//  - Moments: \f$ \int W dD = r(V) \f$ (\f$ \simeq 2\chi|c| \f$ for
//    \f$ |c| \gg \sigma \f$), \f$ \int D\, W dD = D^{(1)} \f$,
//    \f$ \frac12\int D D^T W dD = D^{(2)} \f$ (KramersMoyalCoefficients<2>).
//
// Reach. Since \f$ |D| = k a \f$ and, along any direction, a is distributed like
// \f$ a\, e^{-(a + c\cdot\hat D)^2/(2\sigma^2)} \f$ with \f$ -c\cdot\hat D \le |c| \f$,
// jumps longer than \f$ q_n = k(|c| + n\sigma) \f$ are Gaussian-tail rare. Bounding
// \f$ a \le t + |c| \f$ with \f$ t = a + c\cdot\hat D \ge n\sigma \f$, integrating
// over all directions and using \f$ r \ge \chi\sqrt{2\pi}\sigma \f$ (its value at
// c = 0; r grows with |c|) and \f$ r = 2\chi E|g| \ge 2\chi|c| \f$ (Jensen):
//   \f$ \frac1r\int_{|D| > q_n} W\, dD \le e^{-n^2/2} + \pi Q(n) \f$,
// Q the standard normal upper tail; n = 8 gives 1.5e-14, for every V and M.

#include "gas.h"
#include "kramers_moyal.h"

namespace granbath::kernels
{
  /// Exact transition rate density of the intruder's velocity jumps in a
  /// Gaussian gas, for all masses M: d = 2 (hard disks, below) and d = 3 (hard
  /// spheres, further down).
  template <int dim> class CollisionKernel;

  /// Exact (Gaussian gas, d = 2) transition rate density of the intruder's
  /// velocity jumps, for all masses M.
  template <> class CollisionKernel<2>
  {
  public:
    /// Requires p.dimension == 2, gas.T_g > 0, p.gas_mass > 0 and gas.chi > 0.
    CollisionKernel(const PhysicalParameters &p, const GasState &gas);

    /// \f$ W(V \to V + D) = W_{max}\exp(-(c\cdot\hat D + |D|/k)^2/(2\sigma^2)) \f$,
    /// physical units (rate per unit area of jumps). Relative error a few ulp
    /// times (1 + the exponent) for every D != 0, however small (subnormal D is
    /// rescaled before normalising); at D = 0 exactly the average over
    /// directions \f$ W_{max} e^{-y} I_0(y) \f$, \f$ y = |c|^2/(4\sigma^2) \f$.
    double
    rate_density(const Vec2 &V, const Vec2 &D) const;

    /// The same in polar jump coordinates, \f$ D = q(\cos\theta, \sin\theta) \f$,
    /// q >= 0 (at q = 0 the limit along theta, not the average). For quadrature
    /// remember \f$ d^2D = q\, dq\, d\theta \f$.
    double
    rate_density_polar(const Vec2 &V, double q, double theta) const;

    /// \f$ W_{max} = \chi/(k^2\sqrt{2\pi}\sigma) \f$, the supremum over V and D.
    double
    max_rate_density() const;

    /// \f$ q_n = k(|V - u| + n\sigma) \f$: the fraction of r(V) carried by jumps
    /// longer than this is at most reach_tail_bound(n) (header comment).
    double
    reach(const Vec2 &V, double n_sigmas) const;

    /// \f$ e^{-n^2/2} + \pi Q(n) \f$, the bound on the fraction beyond reach().
    static double
    reach_tail_bound(double n_sigmas);

    /// \f$ k = (1+\alpha) m/(M+m) \f$, exact.
    double
    jump_factor() const;

    /// \f$ \sigma = \sqrt{T_g/m} \f$.
    double
    sigma() const;

  private:
    /// \f$ W_{max} \exp(-(b + q/k)^2/(2\sigma^2)) \f$ with \f$ b = c\cdot\hat D \f$.
    double
    along(double b, double q) const;

    Vec2   u;            ///< gas mean velocity
    double sigma_;       ///< sqrt(T_g/m)
    double k;            ///< jump factor
    double w_max;        ///< chi/(k^2 sqrt(2 pi) sigma)
    double half_over_s2; ///< 1/(2 sigma^2)
  };

  /// Exact (Gaussian gas, d = 3: hard spheres) transition rate density of the
  /// intruder's velocity jumps, for all masses M (docs/physics.md, "Three
  /// dimensions").
  ///
  /// Derivation, as for d = 2: a jump is \f$ D = -k a s \f$, \f$ a = g\cdot s > 0
  /// \f$, s on the unit sphere, so \f$ s = -\hat D \f$ and \f$ a = q/k \f$,
  /// \f$ q = |D| \f$. At fixed s only \f$ v\cdot s \f$ matters: integrating the gas
  /// Gaussian over the plane across s leaves the 1D Gaussian \f$ p_1 \f$, i.e.
  /// the rate density \f$ \chi\, a\, p_1(V\cdot s - a)\, da\, ds \f$. In spherical
  /// jump coordinates \f$ d^3D = q^2 dq\, ds = k^3 a^2 da\, ds \f$, so one power of
  /// a is left over and, with \f$ c = V - u \f$,
  ///   \f$ W(V \to V + D) = \frac{\chi}{k^2 q\sqrt{2\pi}\,\sigma}
  ///       \exp\left(-\frac{(c\cdot\hat D + q/k)^2}{2\sigma^2}\right) \f$.
  ///
  /// Properties.
  ///  - \f$ q W \f$ is bounded by \f$ (qW)_{max} = \chi/(k^2\sqrt{2\pi}\sigma) \f$
  ///    (the d = 2 \f$ W_{max} \f$) for every V and D; W itself has an integrable
  ///    1/q singularity at D = 0 (\f$ \int q^2 W dq \f$ converges), infinite along
  ///    every direction of approach, so rate_density() returns +infinity there:
  ///    the true limit, where any finite value would be arbitrary, and a loud one
  ///    for a quadrature rule that puts a node on the singularity. Rules should
  ///    integrate q times q_rate_density() over dq ds instead, which is bounded
  ///    and continuous in q at fixed direction.
  ///  - As in d = 2 the exponent vanishes on the sphere \f$ q = -k\, c\cdot\hat D
  ///    \f$ (jumps off a grain at rest in the gas frame), through the head-on
  ///    jump D = -k c: a fast intruder jumps as far as k|c|.
  ///  - Moments: \f$ \int W d^3D = r(V) \f$, \f$ \int D\, W d^3D = D^{(1)} \f$,
  ///    \f$ \frac12\int D D^T W d^3D = D^{(2)} \f$ (KramersMoyalCoefficients<3>).
  ///
  /// Reach. Let \f$ q_n = k(|c| + n\sigma) \f$. Over jumps longer than \f$ q_n \f$,
  /// i.e. \f$ a > |c| + n\sigma \f$, the variable \f$ t = a - c\cdot s \f$ (the
  /// Gaussian's argument, \f$ c\cdot\hat D + q/k \f$) satisfies \f$ t \ge a - |c| >
  /// n\sigma \f$ and \f$ a \le t + |c| \f$. At fixed s, \f$ a \to t \f$ is a shift, so
  ///   \f$ \int_{|D| > q_n} W d^3D = \chi\int ds \int_{a > |c|+n\sigma} a\,
  ///       p_1(t)\, da \le 4\pi\chi \int_{n\sigma}^\infty (t + |c|) p_1(t)\, dt
  ///     = 4\pi\chi\,[\sigma\varphi(n) + |c|\, Q(n)] \f$,
  /// \f$ \varphi \f$ the standard normal density, Q its upper tail. Two lower
  /// bounds on \f$ r = \pi\chi E|g| \f$ finish it. With \f$ g = c - w \f$, w the
  /// gas velocity about u (symmetric), \f$ E|g| = \frac12 E(|c - w| + |c + w|)
  /// \ge E|w| = 2\sqrt{2/\pi}\,\sigma \f$ (the triangle inequality), and
  /// \f$ E|g| \ge |E g| = |c| \f$ (Jensen). The first term over
  /// \f$ r \ge 2\sqrt{2\pi}\chi\sigma \f$ is \f$ e^{-n^2/2} \f$, the second over
  /// \f$ r \ge \pi\chi|c| \f$ is \f$ 4Q(n) \f$:
  ///   \f$ \frac1r\int_{|D| > q_n} W\, d^3D \le e^{-n^2/2} + 4Q(n) \f$,
  /// nearly tight at c = 0, where the fraction is exactly \f$ e^{-n^2/2} \f$;
  /// n = 8 gives 1.52e-14, for every V and M.
  template <> class CollisionKernel<3>
  {
  public:
    /// Requires p.dimension == 3, gas.T_g > 0, p.gas_mass > 0 and gas.chi > 0.
    CollisionKernel(const PhysicalParameters &p, const GasState &gas);

    /// \f$ W(V \to V + D) = (qW)_{max}\, q^{-1}\exp(-(c\cdot\hat D +
    /// q/k)^2/(2\sigma^2)) \f$, physical units (rate per unit volume of jumps);
    /// +infinity at D = 0 (header comment), and also for 0 < |D| <
    /// (qW)_max/DBL_MAX, where W is not representable. Tiny D is rescaled
    /// before it is normalised, so the direction keeps full precision.
    double
    rate_density(const Vec<3> &V, const Vec<3> &D) const;

    /// The same in spherical jump coordinates, D = q direction, q >= 0 and
    /// \p direction a unit vector (not checked; +infinity at q = 0). For
    /// quadrature remember \f$ d^3D = q^2 dq\, ds \f$, and prefer q_rate_density().
    double
    rate_density_spherical(const Vec<3> &V, double q, const Vec<3> &direction) const;

    /// \f$ q\, W = (qW)_{max}\exp(-(c\cdot\hat D + q/k)^2/(2\sigma^2)) \f$ at
    /// D = q direction (\p direction a unit vector, not checked): bounded by
    /// max_q_rate_density() and smooth in q >= 0, including q = 0. A rule for
    /// \f$ \int f(D) W d^3D \f$ integrates \f$ f\, q \f$ q_rate_density()
    /// \f$ dq\, ds \f$.
    double
    q_rate_density(const Vec<3> &V, double q, const Vec<3> &direction) const;

    /// \f$ (qW)_{max} = \chi/(k^2\sqrt{2\pi}\sigma) \f$, the supremum of
    /// q_rate_density() over V and D.
    double
    max_q_rate_density() const;

    /// \f$ q_n = k(|V - u| + n\sigma) \f$: the fraction of r(V) carried by jumps
    /// longer than this is at most reach_tail_bound(n) (see above).
    double
    reach(const Vec<3> &V, double n_sigmas) const;

    /// \f$ e^{-n^2/2} + 4 Q(n) \f$, the bound on the fraction beyond reach().
    static double
    reach_tail_bound(double n_sigmas);

    /// \f$ k = (1+\alpha) m/(M+m) \f$, exact.
    double
    jump_factor() const;

    /// \f$ \sigma = \sqrt{T_g/m} \f$.
    double
    sigma() const;

  private:
    /// \f$ (qW)_{max} \exp(-(b + q/k)^2/(2\sigma^2)) \f$ with \f$ b = c\cdot\hat D \f$.
    double
    along(double b, double q) const;

    Vec<3> u;            ///< gas mean velocity
    double sigma_;       ///< sqrt(T_g/m)
    double k;            ///< jump factor
    double qw_max;       ///< chi/(k^2 sqrt(2 pi) sigma)
    double half_over_s2; ///< 1/(2 sigma^2)
  };
} // namespace granbath::kernels
