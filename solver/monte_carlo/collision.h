#pragma once
// The two exact ingredients of a walker's dynamics (PHYSICS.md, "The exact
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

#include <kernels/gas.h>

#include <array>
#include <cmath>

namespace granbath::monte_carlo
{
  using Vec2 = std::array<double, 2>;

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
          mean_speed(sigma * std::sqrt(M_PI / 2.0)), u(p.gas_mean_velocity)
    {
    }

    /// Candidate rate \f$ \Lambda = 2\chi (B + E|w|) \f$ for the bound B >= |V - u|.
    double
    candidate_rate(const double B) const
    {
      return 2.0 * chi * (B + mean_speed);
    }

    /// One candidate for c = V - u with bound B >= |c|: draw the partner from the
    /// tilted density and accept with probability |c - w|/(B + |w|). On acceptance
    /// writes the velocity jump to \p dV and returns true.
    template <class Rng>
    bool
    try_collision(const Vec2 &c, const double B, Rng &rng, Vec2 &dV) const
    {
      const double z1 = rng.normal();
      const double z2 = rng.normal();
      const double r2 = z1 * z1 + z2 * z2;
      double       wx, wy, w_norm;
      if (rng.uniform() * (B + mean_speed) < B)
      {
        wx     = sigma * z1;
        wy     = sigma * z2;
        w_norm = sigma * std::sqrt(r2);
      }
      else
      {
        // Radius sigma |z| with z a 3D standard normal; the azimuth of (z1, z2)
        // is uniform and independent of |z|.
        const double z3      = rng.normal();
        const double norm3sq = r2 + z3 * z3;
        const double scale   = r2 > 0.0 ? sigma * std::sqrt(norm3sq / r2) : 0.0;
        wx                   = scale * z1;
        wy                   = scale * z2;
        w_norm               = sigma * std::sqrt(norm3sq);
      }
      const double gx    = c[0] - wx;
      const double gy    = c[1] - wy;
      const double g2    = gx * gx + gy * gy;
      const double bound = (B + w_norm) * rng.uniform();
      if (bound * bound >= g2) // accept iff U (B + |w|) < |g|
        return false;
      const double S  = 2.0 * rng.uniform() - 1.0; // sin(theta)
      const double C2 = 1.0 - S * S;               // cos^2(theta)
      const double CS = S * std::sqrt(C2);         // cos(theta) sin(theta)
      dV[0]           = -k * (C2 * gx - CS * gy);
      dV[1]           = -k * (C2 * gy + CS * gx);
      return true;
    }
  };

  /// \f$ e^x - 1 \f$ for x <= 0: Taylor polynomial of degree 9 on (-1/16, 0]
  /// (truncation below 4e-18 relative, i.e. round-off), std::expm1 beyond. The OU
  /// step needs it at every candidate, where a h is usually tiny. Evaluated by
  /// Estrin's scheme: the dependency chain is 4 multiply-adds deep instead of 9.
  inline double
  expm1_nonpositive(const double x)
  {
    if (x > -0.0625)
    {
      // e^x - 1 = x P(x), P(x) = sum_{n=0}^{8} x^n/(n+1)!
      const double x2 = x * x, x4 = x2 * x2;
      const double p01 = 1.0 + x * (1.0 / 2.0);
      const double p23 = 1.0 / 6.0 + x * (1.0 / 24.0);
      const double p45 = 1.0 / 120.0 + x * (1.0 / 720.0);
      const double p67 = 1.0 / 5040.0 + x * (1.0 / 40320.0);
      const double p8  = 1.0 / 362880.0;
      const double p03 = p01 + x2 * p23;
      const double p47 = p45 + x2 * p67;
      return x * (p03 + x4 * (p47 + x4 * p8));
    }
    return std::expm1(x);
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

    template <class Rng>
    void
    advance(Vec2 &V, const double h, Rng &rng) const
    {
      const double em1   = expm1_nonpositive(-rate * h);
      const double decay = 1.0 + em1;
      // 1 - e^{-2ah} = (1 - e^{-ah})(1 + e^{-ah}), accurate for small a h.
      const double deviation = std::sqrt(variance * (-em1) * (2.0 + em1));
      V[0]                   = decay * V[0] + deviation * rng.normal();
      V[1]                   = decay * V[1] + deviation * rng.normal();
    }
  };
} // namespace granbath::monte_carlo
