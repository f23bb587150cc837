// The hard-sphere (d = 3) jump moments; the derivation is in kramers_moyal.h.
#include "kramers_moyal.h"

#include <cmath>
#include <stdexcept>

namespace granbath::kernels
{
  namespace internal
  {
    double
    kummer_negative_argument(const double a, const double b, const double x)
    {
      // 1F1(a; b; -x) = e^{-x} 1F1(b - a; b; x); term ratio
      // t_{n+1}/t_n = (b - a + n) x / ((b + n)(n + 1)) > 0. The ratio falls below
      // 1/2 once n > 2x + 2(b - a), after which the tail is below the last term:
      // stopping at round-off of the sum bounds the truncation by it.
      double term = 1.0, sum = 1.0;
      for (unsigned int n = 0; n < 400; ++n)
      {
        term *= (b - a + n) * x / ((b + n) * (n + 1.0));
        sum += term;
        if (term <= 1e-17 * sum && n > 2.0 * x)
          break;
      }
      return std::exp(-x) * sum;
    }

    namespace
    {
      /// \f$ C_n = 2^{n/2}\Gamma(\frac{n+3}2)/\Gamma(\frac32) = E|z|^n \f$:
      /// \f$ C_1 = 2\sqrt{2/\pi} \f$, \f$ C_3 = 8\sqrt{2/\pi} \f$,
      /// \f$ C_5 = 48\sqrt{2/\pi} \f$.
      double
      central_moment(const unsigned int n)
      {
        const double root = std::sqrt(2.0 / M_PI);
        return n == 1 ? 2.0 * root : n == 3 ? 8.0 * root : 48.0 * root;
      }

      /// erf(u/sqrt 2), sqrt(2/pi) e^{-u^2/2}: the two functions of the closed forms.
      struct ClosedFormParts
      {
        double erf_part, exp_part;
      };

      ClosedFormParts
      closed_form_parts(const double u)
      {
        return {std::erf(u / std::sqrt(2.0)),
                std::sqrt(2.0 / M_PI) * std::exp(-0.5 * u * u)};
      }
    } // namespace

    double
    hard_sphere_moment_series(const unsigned int n, const double u)
    {
      if (n != 1 && n != 3 && n != 5)
        throw std::invalid_argument("hard_sphere_moment_series: n is 1, 3 or 5");
      return central_moment(n) * kummer_negative_argument(-0.5 * n, 1.5, 0.5 * u * u);
    }

    double
    hard_sphere_moment_closed_form(const unsigned int n, const double u)
    {
      const auto [E, e] = closed_form_parts(u);
      const double u2   = u * u;
      switch (n)
      {
      case 1:
        return (u + 1.0 / u) * E + e;
      case 3:
        return (u2 * u + 6.0 * u + 3.0 / u) * E + (u2 + 5.0) * e;
      case 5:
        return (u2 * u2 * u + 15.0 * u2 * u + 45.0 * u + 15.0 / u) * E +
               (u2 * u2 + 14.0 * u2 + 33.0) * e;
      default:
        throw std::invalid_argument("hard_sphere_moment_closed_form: n is 1, 3 or 5");
      }
    }
  } // namespace internal

  KramersMoyalCoefficients<3>::KramersMoyalCoefficients(const PhysicalParameters &p,
                                                        const GasState           &gas)
  {
    if (p.dimension != 3)
      throw std::invalid_argument(
          "KramersMoyalCoefficients<3>: the parameters are not three-dimensional");
    if (!(gas.T_g > 0.0) || !(p.gas_mass > 0.0))
      throw std::invalid_argument(
          "KramersMoyalCoefficients<3>: needs a gas temperature and gas mass > 0");
    u_gas       = p.gas_mean<3>();
    sigma       = std::sqrt(gas.T_g / p.gas_mass);
    k           = kernels::jump_factor(p);
    rate_scale  = M_PI * gas.chi * sigma;
    drift_scale = 0.5 * M_PI * k * gas.chi * sigma;
    diff_scale  = M_PI / 120.0 * k * k * gas.chi * sigma * sigma * sigma;
  }

  double
  KramersMoyalCoefficients<3>::jump_factor() const
  {
    return k;
  }

  std::array<double, 3>
  KramersMoyalCoefficients<3>::shapes(const double u) const
  {
    using internal::kummer_negative_argument;
    const double C3 = 8.0 * std::sqrt(2.0 / M_PI), C5 = 6.0 * C3;
    if (u <= internal::hard_sphere_series_switch)
    {
      const double x = 0.5 * u * u;
      return {{C3 / 3.0 * kummer_negative_argument(-0.5, 2.5, x),
               5.0 * C5 / 3.0 * kummer_negative_argument(-1.5, 2.5, x),
               C5 * kummer_negative_argument(-0.5, 3.5, x)}};
    }
    // The closed forms, from E_3 and E_5 by differentiation
    // (d erf(u/sqrt2)/du = sqrt(2/pi) e^{-u^2/2}).
    const auto [E, e] = internal::closed_form_parts(u);
    const double i1 = 1.0 / u, i2 = i1 * i1, i3 = i2 * i1, i4 = i2 * i2;
    const double drift = (u + 2.0 * i1 - i3) * E + (1.0 + i2) * e;
    const double perp  = (5.0 * u * u * u + 45.0 * u + 45.0 * i1 - 15.0 * i3) * E +
                        (5.0 * u * u + 40.0 + 15.0 * i2) * e;
    const double anisotropy = (15.0 * u + 45.0 * i1 - 45.0 * i3 + 45.0 * i4 * i1) * E +
                              (15.0 + 30.0 * i2 - 45.0 * i4) * e;
    return {{drift, perp, anisotropy}};
  }

  namespace
  {
    /// E_1(u), the shape of r: series below the switch, closed form above.
    double
    rate_shape(const double u)
    {
      return u <= internal::hard_sphere_series_switch
                 ? internal::hard_sphere_moment_series(1, u)
                 : internal::hard_sphere_moment_closed_form(1, u);
    }
  } // namespace

  double
  KramersMoyalCoefficients<3>::collision_rate(const Vec<3> &V) const
  {
    double c2 = 0;
    for (int i = 0; i < 3; ++i)
      c2 += (V[i] - u_gas[i]) * (V[i] - u_gas[i]);
    return rate_scale * rate_shape(std::sqrt(c2) / sigma);
  }

  JumpMoments<3>
  KramersMoyalCoefficients<3>::operator()(const Vec<3> &V) const
  {
    Vec<3> c{};
    double c2 = 0;
    for (int i = 0; i < 3; ++i)
    {
      c[i] = V[i] - u_gas[i];
      c2 += c[i] * c[i];
    }
    const double u                       = std::sqrt(c2) / sigma;
    const auto [drift, perp, anisotropy] = shapes(u);
    const double   drift_over_c          = -drift_scale * drift;
    const double   d_perp                = diff_scale * perp;
    const double   b                     = diff_scale / (sigma * sigma) * anisotropy;
    JumpMoments<3> m{};
    m.rate = rate_scale * rate_shape(u);
    for (int i = 0; i < 3; ++i)
    {
      m.D1[i]     = drift_over_c * c[i];
      m.div_D2[i] = -1.5 * k * m.D1[i];
      m.D2[i][i]  = d_perp + b * c[i] * c[i];
      // One product per pair: D2 is symmetric to the bit.
      for (int j = 0; j < i; ++j)
        m.D2[i][j] = m.D2[j][i] = b * c[i] * c[j];
    }
    return m;
  }

  double
  KramersMoyalCoefficients<3>::drift_radial(const double c) const
  {
    return -drift_scale * shapes(c / sigma)[0] * c;
  }

  double
  KramersMoyalCoefficients<3>::diffusion_perpendicular(const double c) const
  {
    return diff_scale * shapes(c / sigma)[1];
  }

  double
  KramersMoyalCoefficients<3>::diffusion_parallel(const double c) const
  {
    const auto s = shapes(c / sigma);
    return diff_scale * (s[1] + c * c / (sigma * sigma) * s[2]);
  }

  double
  KramersMoyalCoefficients<3>::diffusion_anisotropy(const double c) const
  {
    return diff_scale / (sigma * sigma) * shapes(c / sigma)[2];
  }
} // namespace granbath::kernels
