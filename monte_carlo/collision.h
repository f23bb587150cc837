#pragma once
// The two exact ingredients of a walker's dynamics (docs/physics.md, "The exact
// collision process"), shared by the engine and its unit tests.
//
// 1. Gas collisions. For intruder velocity V and gas velocity v (g = V - v) the
//    rate density is \f$ \chi (g\cdot s)_+ p(v)\, ds\, dv \f$ with s on the unit
//    circle, and the jump is \f$ V \to V - k (g\cdot s) s \f$,
//    \f$ k = (1+\alpha) m/(M+m) \f$. Write w = v - u ~ N(0, sigma^2 I) and
//    c = V - u, so g = c - w.
//    - Direction: given g, \f$ \int ds (g\cdot s)_+ = 2|g| \f$ and the angle theta
//      between s and g has density cos(theta)/2 on (-pi/2, pi/2), sampled exactly
//      by sin(theta) = 2U - 1. Then
//      \f$ \Delta V = -k (\cos^2\theta\, g + \cos\theta \sin\theta\, g^\perp) \f$,
//      g^perp = (-g_y, g_x): no trigonometric call.
//    - Partner: the rate in w is \f$ 2\chi |c - w| p(w) \f$. For any B >= |c|,
//      \f$ |c - w| \le B + |w| \f$, so candidates arrive at the constant rate
//      \f$ \Lambda = 2\chi (B + E|w|) \f$, \f$ E|w| = \sigma\sqrt{\pi/2} \f$, with
//      w from the tilted density (B + |w|) p(w)/(B + E|w|): with probability
//      B/(B + E|w|) a plain Gaussian, otherwise |w| p(w)/E|w|, whose radius in 2D is
//      sigma times the norm of a 3D standard normal and whose angle is uniform.
//      A candidate is accepted with probability |c - w|/(B + |w|) <= 1.
//    Thinning a Poisson process of rate Lambda this way yields exactly the
//    collision process of the master equation, as long as |c| <= B holds at every
//    candidate (the engine counts the candidates where it does not).
//
// 2. The bath between collisions: \f$ M dV = -\gamma_b V dt + \sqrt{2\gamma_b T_b} dW
// \f$,
//    advanced with its exact transition over any interval h:
//    \f$ V(h) = e^{-a h} V(0) + \sqrt{(T_b/M)(1 - e^{-2 a h})}\, \xi \f$, a =
//    gamma_b/M.

#include "random.h"
#include "simd.h"

#include <kernels/gas.h>

#include <array>
#include <cmath>

namespace granbath::monte_carlo
{
  using kernels::Vec2;

  /// Candidate-and-accept sampler of gas collisions (exact for any B >= |c|).
  struct CollisionSampler
  {
    double k;          ///< jump factor (1+alpha) m/(M+m)
    double chi;        ///< g2/l0
    double sigma;      ///< gas thermal speed per component, sqrt(T_g/m)
    double mean_speed; ///< E|w| = sigma sqrt(pi/2)
    Vec2   u;          ///< gas mean velocity

    CollisionSampler() = default;

    CollisionSampler(const kernels::PhysicalParameters &p, const kernels::GasState &gas)
        : k(kernels::jump_factor(p)), chi(gas.chi),
          sigma(std::sqrt(gas.T_g / p.gas_mass)),
          mean_speed(sigma * std::sqrt(M_PI / 2.0)), u(p.gas_mean<2>())
    {
    }

    /// Candidate rate \f$ \Lambda = 2\chi (B + E|w|) \f$ for the bound B >= |V - u|.
    double
    candidate_rate(const double B) const
    {
      return 2.0 * chi * (B + mean_speed);
    }

    /// The variates one candidate uses: three N(0,1) and two U[0,1) (T: a
    /// double, or a simd::vd for several walkers at once).
    template <class T> struct Variates
    {
      T z1, z2, z3; ///< partner
      T mixture;    ///< which part of the tilted density, then the thinning
      T direction;  ///< sin(theta) = 2 direction - 1
    };

    /// One candidate for c = V - u with bound B >= |c|, as a pure function of its
    /// variates, without a branch (T = simd::vd evaluates four walkers at once,
    /// with the same rounding): the partner from the tilted density, accepted
    /// with probability |c - w|/(B + |w|). Writes the velocity jump to dV (0 if
    /// rejected) and returns whether it was accepted (bool, or a lane mask).
    template <class T>
    GRANBATH_SIMD_INLINE auto
    candidate(
        const T cx, const T cy, const T B, const Variates<T> &r, T &dVx, T &dVy) const
    {
      using simd::splat;
      using simd::sqrt;
      // With probability B/(B + E|w|) a plain Gaussian w = sigma (z1, z2);
      // otherwise radius sigma |z| with z a 3D standard normal, the azimuth of
      // (z1, z2) (uniform, independent of |z|). Both as w = scale (z1, z2) with
      // |w| = sigma sqrt(q): q/r2 = 1 exactly for the plain Gaussian.
      // The mixture uniform, rescaled to its part, is again uniform on [0, 1)
      // and independent of the choice: it is the thinning uniform (it keeps at
      // least 53 - log2((B + E|w|)/min(B, E|w|)) random bits).
      const T    r2       = r.z1 * r.z1 + r.z2 * r.z2;
      const T    m_scaled = r.mixture * (B + mean_speed);
      const auto plain    = m_scaled < B;
      const T    accept   = plain ? m_scaled / B : (m_scaled - B) / mean_speed;
      const T    q        = plain ? r2 : r2 + r.z3 * r.z3;
      const T    w_norm   = sigma * sqrt(q);
      const auto nonzero  = r2 > 0.0;
      const T    scale =
          nonzero ? sigma * sqrt(q / (nonzero ? r2 : splat<T>(1.0))) : splat<T>(0.0);
      const T    gx    = cx - scale * r.z1;
      const T    gy    = cy - scale * r.z2;
      const T    g2    = gx * gx + gy * gy;
      const T    bound = (B + w_norm) * accept;
      const auto hit   = bound * bound < g2;      // U (B + |w|) < |g|
      const T    S     = 2.0 * r.direction - 1.0; // sin(theta)
      const T    C2    = 1.0 - S * S;             // cos^2(theta)
      const T    CS    = S * sqrt(C2);            // cos(theta) sin(theta)
      const T    f     = hit ? splat<T>(-k) : splat<T>(0.0);
      dVx              = f * (C2 * gx - CS * gy);
      dVy              = f * (C2 * gy + CS * gx);
      return hit;
    }

    /// One candidate drawing its variates from \p rng (in the order of Variates).
    template <class Rng>
    bool
    try_collision(const Vec2 &c, const double B, Rng &rng, Vec2 &dV) const
    {
      Variates<double> r;
      r.z1        = rng.normal();
      r.z2        = rng.normal();
      r.z3        = rng.normal();
      r.mixture   = rng.uniform();
      r.direction = rng.uniform();
      return candidate(c[0], c[1], B, r, dV[0], dV[1]);
    }
  };

  /// Where the Taylor form of expm1 below stops being used.
  constexpr double expm1_taylor_limit = -0.0625;

  /// \f$ e^x - 1 \f$ on (-1/16, 0] by its Taylor polynomial of degree 9
  /// (truncation below 4e-18 relative, i.e. round-off), evaluated by Estrin's
  /// scheme: the dependency chain is 4 multiply-adds deep instead of 9. T: a
  /// double or a simd::vd.
  template <class T>
  GRANBATH_SIMD_INLINE T
  expm1_taylor(const T x)
  {
    // e^x - 1 = x P(x), P(x) = sum_{n=0}^{8} x^n/(n+1)!
    const T x2 = x * x, x4 = x2 * x2;
    const T p01 = 1.0 + x * (1.0 / 2.0);
    const T p23 = 1.0 / 6.0 + x * (1.0 / 24.0);
    const T p45 = 1.0 / 120.0 + x * (1.0 / 720.0);
    const T p67 = 1.0 / 5040.0 + x * (1.0 / 40320.0);
    const T p03 = p01 + x2 * p23;
    const T p47 = p45 + x2 * p67;
    return x * (p03 + x4 * (p47 + x4 * (1.0 / 362880.0)));
  }

  /// \f$ e^x - 1 \f$ for x <= 0: the Taylor form on (-1/16, 0], std::expm1
  /// beyond. The OU step needs it at every candidate, where a h is usually tiny.
  inline double
  expm1_nonpositive(const double x)
  {
    return x > expm1_taylor_limit ? expm1_taylor(x) : std::expm1(x);
  }

  /// Exact Ornstein-Uhlenbeck transition of the bath.
  struct BathTransition
  {
    double rate;     ///< a = gamma_b/M
    double variance; ///< stationary variance per component, T_b/M

    BathTransition() = default;

    explicit BathTransition(const kernels::PhysicalParameters &p)
        : rate(p.bath_drag / p.intruder_mass),
          variance(p.bath_temperature / p.intruder_mass)
    {
    }

    /// Standard deviation per component of the noise accumulated over h.
    double
    noise_deviation(const double h) const
    {
      const double em1 = expm1_nonpositive(-rate * h); // e^{-a h} - 1
      return std::sqrt(variance * (-em1) * (2.0 + em1));
    }

    /// The transition over h as a pure function of em1 = e^{-a h} - 1 and two
    /// N(0,1) variates.
    template <class T>
    GRANBATH_SIMD_INLINE void
    advance(T &Vx, T &Vy, const T em1, const T n1, const T n2) const
    {
      const T decay = 1.0 + em1;
      // 1 - e^{-2ah} = (1 - e^{-ah})(1 + e^{-ah}), accurate for small a h.
      const T deviation = simd::sqrt(variance * (-em1) * (2.0 + em1));
      Vx                = decay * Vx + deviation * n1;
      Vy                = decay * Vy + deviation * n2;
    }

    template <class Rng>
    void
    advance(Vec2 &V, const double h, Rng &rng) const
    {
      const double n1 = rng.normal();
      const double n2 = rng.normal();
      advance<double>(V[0], V[1], expm1_nonpositive(-rate * h), n1, n2);
    }
  };
} // namespace granbath::monte_carlo
