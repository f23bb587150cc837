#pragma once
// The two exact ingredients of a walker's dynamics (docs/physics.md, "The exact
// collision process" and "Three dimensions"), shared by the engine and its unit
// tests, for d = 2 (disks) and d = 3 (spheres).
//
// 1. Gas collisions. For intruder velocity V and gas velocity v (g = V - v) the
//    rate density is \f$ \chi (g\cdot s)_+ p(v)\, ds\, dv \f$ with s on the unit
//    circle (sphere), and the jump is \f$ V \to V - k (g\cdot s) s \f$,
//    \f$ k = (1+\alpha) m/(M+m) \f$. Write w = v - u ~ N(0, sigma^2 I) and
//    c = V - u, so g = c - w. \f$ \int ds (g\cdot s)_+ = c_d |g| \f$ with
//    c_2 = 2, c_3 = pi.
//    - Direction, d = 2: the angle theta between s and g has density
//      cos(theta)/2 on (-pi/2, pi/2), sampled exactly by sin(theta) = 2U - 1. Then
//      \f$ \Delta V = -k (\cos^2\theta\, g + \cos\theta \sin\theta\, g^\perp) \f$,
//      g^perp = (-g_y, g_x): no trigonometric call.
//    - Direction, d = 3: mu = cos(theta) has density 2 mu on [0, 1], so mu^2 = U
//      is uniform; the azimuth around g is uniform, taken as the direction e of
//      the projection of a 3D standard normal n onto the plane perpendicular to
//      g (an isotropic Gaussian projected onto a plane is isotropic in it, and
//      independent of U). Then
//      \f$ \Delta V = -k (U g + \sqrt{U(1-U)}\, |g|\, e) \f$: no trigonometric
//      call, no branch, one division and one square root.
//    - Partner: the rate in w is \f$ c_d\chi |c - w| p(w) \f$. For any B >= |c|,
//      \f$ |c - w| \le B + |w| \f$, so candidates arrive at the constant rate
//      \f$ \Lambda = c_d\chi (B + E|w|) \f$, \f$ E|w| = \sigma\sqrt{\pi/2} \f$ (2D),
//      \f$ 2\sigma\sqrt{2/\pi} \f$ (3D), with w from the tilted density
//      (B + |w|) p(w)/(B + E|w|): with probability B/(B + E|w|) a plain Gaussian,
//      otherwise |w| p(w)/E|w|, whose radius is sigma times the norm of a
//      (d+1)-dimensional standard normal and whose direction is uniform.
//      A candidate is accepted with probability |c - w|/(B + |w|) <= 1.
//    Thinning a Poisson process of rate Lambda this way yields exactly the
//    collision process of the master equation, as long as |c| <= B holds at every
//    candidate (the engine counts the candidates where it does not).
//
// 2. The bath between collisions: \f$ M dV = -\gamma_b V dt + \sqrt{2\gamma_b T_b} dW
// \f$,
//    advanced with its exact transition over any interval h, per component:
//    \f$ V(h) = e^{-a h} V(0) + \sqrt{(T_b/M)(1 - e^{-2 a h})}\, \xi \f$, a =
//    gamma_b/M.

#include "random.h"
#include "simd.h"

#include <kernels/gas.h>

#include <array>
#include <cmath>

namespace granbath::monte_carlo
{
  using kernels::Vec;
  using kernels::Vec2;

  /// A velocity of d components (T: a double, or a simd::vd for several walkers).
  template <class T, int dim> using VecOf = std::array<T, dim>;

  /// Candidate-and-accept sampler of gas collisions (exact for any B >= |c|).
  template <int dim> struct CollisionSampler
  {
    static_assert(dim == 2 || dim == 3);

    double   k;          ///< jump factor (1+alpha) m/(M+m)
    double   chi;        ///< g2/l0
    double   sigma;      ///< gas thermal speed per component, sqrt(T_g/m)
    double   mean_speed; ///< E|w|: sigma sqrt(pi/2) (2D), 2 sigma sqrt(2/pi) (3D)
    Vec<dim> u;          ///< gas mean velocity
    /// \f$ \int ds (g\cdot s)_+ / |g| \f$: 2 (2D), pi (3D).
    static constexpr double surface = dim == 2 ? 2.0 : M_PI;

    CollisionSampler() = default;

    CollisionSampler(const kernels::PhysicalParameters &p, const kernels::GasState &gas)
        : k(kernels::jump_factor(p)), chi(gas.chi),
          sigma(std::sqrt(gas.T_g / p.gas_mass)),
          mean_speed(dim == 2 ? sigma * std::sqrt(M_PI / 2.0)
                              : 2.0 * sigma * std::sqrt(2.0 / M_PI)),
          u(p.gas_mean<dim>())
    {
    }

    /// Candidate rate \f$ \Lambda = c_d\chi (B + E|w|) \f$ for the bound B >= |V - u|.
    double
    candidate_rate(const double B) const
    {
      return surface * chi * (B + mean_speed);
    }

    /// The variates one candidate uses: d + 1 N(0,1) for the partner, two
    /// U[0,1), and in 3D three N(0,1) for the azimuth (T: a double, or a
    /// simd::vd for several walkers at once).
    template <class T> struct Variates
    {
      std::array<T, dim + 1> z;       ///< partner
      T                      mixture; ///< part of the tilted density, then the thinning
      T                      direction; ///< 2D: sin(theta) = 2 U - 1; 3D: mu^2 = U
      std::array<T, dim == 3 ? 3 : 0>
          azimuth; ///< 3D: projected onto the plane perpendicular to g
    };

    /// The number of N(0,1) in Variates.
    static constexpr unsigned int n_normals = dim == 2 ? 3 : 7;

    /// One candidate for c = V - u with bound B >= |c|, as a pure function of its
    /// variates, without a branch (T = simd::vd evaluates several walkers at
    /// once, with the same rounding): the partner from the tilted density,
    /// accepted with probability |c - w|/(B + |w|). Writes the velocity jump to
    /// dV (0 if rejected) and returns whether it was accepted (bool, or a lane
    /// mask).
    template <class T>
    GRANBATH_SIMD_INLINE auto
    candidate(const VecOf<T, dim> &c,
              const T              B,
              const Variates<T>   &r,
              VecOf<T, dim>       &dV) const
    {
      using simd::splat;
      using simd::sqrt;
      // With probability B/(B + E|w|) a plain Gaussian w = sigma z[0..d);
      // otherwise radius sigma |z| with z a (d+1)-dimensional standard normal,
      // the direction of z[0..d) (uniform, independent of |z|). Both as
      // w = scale z[0..d) with |w| = sigma sqrt(q): q/r2 = 1 exactly for the
      // plain Gaussian. The mixture uniform, rescaled to its part, is again
      // uniform on [0, 1) and independent of the choice: it is the thinning
      // uniform (it keeps at least 53 - log2((B + E|w|)/min(B, E|w|)) random
      // bits).
      T r2 = r.z[0] * r.z[0];
      for (int i = 1; i < dim; ++i)
        r2 = r2 + r.z[i] * r.z[i];
      const T    m_scaled = r.mixture * (B + mean_speed);
      const auto plain    = m_scaled < B;
      // One division of the selected operands (correctly rounded: the same
      // bits as selecting between two quotients).
      const T accept =
          (plain ? m_scaled : m_scaled - B) / (plain ? B : splat<T>(mean_speed));
      const T    q       = plain ? r2 : r2 + r.z[dim] * r.z[dim];
      const T    w_norm  = sigma * sqrt(q);
      const auto nonzero = r2 > 0.0;
      const T    scale =
          nonzero ? sigma * sqrt(q / (nonzero ? r2 : splat<T>(1.0))) : splat<T>(0.0);
      VecOf<T, dim> g;
      for (int i = 0; i < dim; ++i)
        g[i] = c[i] - scale * r.z[i];
      T g2 = g[0] * g[0];
      for (int i = 1; i < dim; ++i)
        g2 = g2 + g[i] * g[i];
      const T    bound = (B + w_norm) * accept;
      const auto hit   = bound * bound < g2; // U (B + |w|) < |g|
      const T    f     = hit ? splat<T>(-k) : splat<T>(0.0);
      if constexpr (dim == 2)
      {
        const T S  = 2.0 * r.direction - 1.0; // sin(theta)
        const T C2 = 1.0 - S * S;             // cos^2(theta)
        const T CS = S * sqrt(C2);            // cos(theta) sin(theta)
        dV[0]      = f * (C2 * g[0] - CS * g[1]);
        dV[1]      = f * (C2 * g[1] + CS * g[0]);
      }
      else
      {
        // e = p/|p| with p = |g|^2 n - (n.g) g, the projection of n scaled by
        // |g|^2 (no division): U g + sqrt(U (1-U)) |g| e
        // = U g + sqrt(U (1-U) |g|^2/|p|^2) p. p = 0 (g = 0, never a hit, or n
        // along g: probability 0) gives dV = U g, finite.
        const VecOf<T, 3> &n  = r.azimuth;
        const T            ng = n[0] * g[0] + n[1] * g[1] + n[2] * g[2];
        VecOf<T, 3>        p;
        for (int i = 0; i < 3; ++i)
          p[i] = g2 * n[i] - ng * g[i];
        const T    p2     = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        const auto spread = p2 > 0.0;
        const T    U      = r.direction; // mu^2
        const T    a = spread ? sqrt(U * (1.0 - U) * g2 / (spread ? p2 : splat<T>(1.0)))
                              : splat<T>(0.0);
        for (int i = 0; i < 3; ++i)
          dV[i] = f * (U * g[i] + a * p[i]);
      }
      return hit;
    }

    /// One candidate drawing its variates from \p rng (in the order of Variates).
    template <class Rng>
    bool
    try_collision(const Vec<dim> &c, const double B, Rng &rng, Vec<dim> &dV) const
    {
      Variates<double> r;
      for (double &z : r.z)
        z = rng.normal();
      r.mixture   = rng.uniform();
      r.direction = rng.uniform();
      for (double &n : r.azimuth)
        n = rng.normal();
      return candidate<double>(c, B, r, dV);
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

    /// The transition over h as a pure function of em1 = e^{-a h} - 1 and d
    /// N(0,1) variates.
    template <class T, std::size_t dim>
    GRANBATH_SIMD_INLINE void
    advance(std::array<T, dim> &V, const T em1, const T *n) const
    {
      const T decay = 1.0 + em1;
      // 1 - e^{-2ah} = (1 - e^{-ah})(1 + e^{-ah}), accurate for small a h.
      const T deviation = simd::sqrt(variance * (-em1) * (2.0 + em1));
      for (std::size_t i = 0; i < dim; ++i)
        V[i] = decay * V[i] + deviation * n[i];
    }

    template <std::size_t dim, class Rng>
    void
    advance(std::array<double, dim> &V, const double h, Rng &rng) const
    {
      double n[dim];
      for (double &x : n)
        x = rng.normal();
      advance<double, dim>(V, expm1_nonpositive(-rate * h), n);
    }
  };
} // namespace granbath::monte_carlo
