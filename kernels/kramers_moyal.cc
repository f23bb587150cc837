#include "kramers_moyal.h"

#include <gsl/gsl_sf_bessel.h>

#include <cmath>
#include <stdexcept>

namespace granbath::kernels
{
  namespace internal
  {
    std::array<double, 2>
    scaled_bessel_i0_i1(const double y)
    {
      // Below y = 1e-3 we sum the power series ourselves, for two reasons:
      // GSL's I1_scaled returns 0.5 y without the e^{-y} factor for
      // y < sqrt(8 DBL_EPSILON) ~ 4e-8 (relative error y, which the 1/y of the
      // anisotropy closed form would expose), and it raises an underflow error
      // (abort under the default handler) for 0 < y < 2 DBL_MIN. The dropped terms
      // are relative y^6/2304 < 1e-21 here.
      if (y < 1e-3)
      {
        const double e  = std::exp(-y);
        const double y2 = y * y;
        return {{e * (1.0 + y2 * (0.25 + y2 / 64.0)),
                 e * 0.5 * y * (1.0 + y2 * (0.125 + y2 / 192.0))}};
      }
      return {{gsl_sf_bessel_I0_scaled(y), gsl_sf_bessel_I1_scaled(y)}};
    }

    double
    anisotropy_shape_series(const double y)
    {
      // 1F1(a; b; z) with a = -1/2, b = 3, z = -2y; term ratio
      // t_{n+1}/t_n = (a+n) z / ((b+n)(n+1)). For y <= 0.5 (|z| <= 1) the terms
      // after t_1 alternate and decrease monotonically, so stopping when a term
      // falls below round-off of the sum bounds the truncation error by it.
      const double z    = -2.0 * y;
      double       term = 1.0;
      double       sum  = 1.0;
      for (unsigned int n = 0; n < 200; ++n)
      {
        term *= (n - 0.5) * z / ((n + 3.0) * (n + 1.0));
        sum += term;
        if (std::abs(term) <= 1e-17 * std::abs(sum))
          break;
      }
      return sum;
    }

    double
    anisotropy_shape_closed_form(const double y)
    {
      const auto [i0, i1] = scaled_bessel_i0_i1(y);
      return (4.0 / 15.0) * ((4.0 * y + 4.0) * i0 + (4.0 * y + 2.0 - 0.5 / y) * i1);
    }

    namespace
    {
      double
      anisotropy_shape(const double y)
      {
        return y < anisotropy_series_switch ? anisotropy_shape_series(y)
                                            : anisotropy_shape_closed_form(y);
      }

      // The bracketed shape functions of Dpar and Dperp, written in y
      // (u2 = 4y): Dpar = (K/30) parallel_shape, Dperp = (K/30) perp_shape.
      // All terms are positive except -6 I1 ~ -3y against 30: no cancellation.
      double
      parallel_shape(const double y, const double i0, const double i1)
      {
        return (128.0 * y * y + 168.0 * y + 30.0) * i0 +
               (128.0 * y * y + 104.0 * y - 6.0) * i1;
      }

      double
      perpendicular_shape(const double y, const double i0, const double i1)
      {
        return (32.0 * y * y + 72.0 * y + 30.0) * i0 +
               (32.0 * y * y + 56.0 * y + 6.0) * i1;
      }

      // (4y+3) I0 + (4y+1) I1: the shape of D1/c and of div D2/c.
      double
      drift_shape(const double y, const double i0, const double i1)
      {
        return (4.0 * y + 3.0) * i0 + (4.0 * y + 1.0) * i1;
      }
    } // namespace
  }   // namespace internal

  KramersMoyalCoefficients<2>::KramersMoyalCoefficients(const PhysicalParameters &p,
                                                        const GasState           &gas)
  {
    if (p.dimension != 2)
      throw std::invalid_argument(
          "KramersMoyalCoefficients: the exact coefficients are implemented for "
          "dimension = 2 only");
    if (!(gas.T_g > 0.0) || !(p.gas_mass > 0.0))
      throw std::invalid_argument(
          "KramersMoyalCoefficients: needs a gas temperature and gas mass > 0");
    u                         = p.gas_mean<2>();
    sigma                     = std::sqrt(gas.T_g / p.gas_mass);
    k                         = kernels::jump_factor(p);
    const double root_half_pi = std::sqrt(0.5 * M_PI);
    rate_scale                = gas.chi * root_half_pi * sigma;
    drift_scale               = (2.0 / 3.0) * k * gas.chi * root_half_pi * sigma;
    diff_scale                = k * k * gas.chi * root_half_pi * sigma * sigma * sigma;
  }

  double
  KramersMoyalCoefficients<2>::jump_factor() const
  {
    return k;
  }

  double
  KramersMoyalCoefficients<2>::collision_rate(const Vec2 &V) const
  {
    const double cx = V[0] - u[0], cy = V[1] - u[1];
    const double y      = (cx * cx + cy * cy) / (4.0 * sigma * sigma);
    const auto [i0, i1] = internal::scaled_bessel_i0_i1(y);
    return rate_scale * ((2.0 + 4.0 * y) * i0 + 4.0 * y * i1);
  }

  JumpMoments<2>
  KramersMoyalCoefficients<2>::operator()(const Vec2 &V) const
  {
    const Vec2   c{{V[0] - u[0], V[1] - u[1]}};
    const double y      = (c[0] * c[0] + c[1] * c[1]) / (4.0 * sigma * sigma);
    const auto [i0, i1] = internal::scaled_bessel_i0_i1(y);

    JumpMoments<2> m{};
    m.rate = rate_scale * ((2.0 + 4.0 * y) * i0 + 4.0 * y * i1);

    // D1 = f c with f = -(2/3) k chi sqrt(pi/2) sigma [(4y+3) I0 + (4y+1) I1];
    // div D2 = (K/sigma^2) [(4y+3) I0 + (4y+1) I1] c = -(3k/2) D1.
    const double shape        = internal::drift_shape(y, i0, i1);
    const double drift_over_c = -drift_scale * shape;
    const double div_over_c   = diff_scale / (sigma * sigma) * shape;

    // D2 = Dperp I + b c c^T with b = (Dpar - Dperp)/c^2 = (3/4)(K/sigma^2) F(y).
    const double d_perp = diff_scale / 30.0 * internal::perpendicular_shape(y, i0, i1);
    const double b =
        0.75 * diff_scale / (sigma * sigma) * internal::anisotropy_shape(y);

    for (unsigned int i = 0; i < 2; ++i)
    {
      m.D1[i]     = drift_over_c * c[i];
      m.div_D2[i] = div_over_c * c[i];
      m.D2[i][i]  = d_perp + b * c[i] * c[i];
    }
    // One product for both off-diagonal entries: D2 is symmetric to the bit.
    m.D2[0][1] = m.D2[1][0] = b * c[0] * c[1];
    return m;
  }

  double
  KramersMoyalCoefficients<2>::drift_radial(const double c) const
  {
    const double y      = c * c / (4.0 * sigma * sigma);
    const auto [i0, i1] = internal::scaled_bessel_i0_i1(y);
    return -drift_scale * internal::drift_shape(y, i0, i1) * c;
  }

  double
  KramersMoyalCoefficients<2>::diffusion_parallel(const double c) const
  {
    const double y      = c * c / (4.0 * sigma * sigma);
    const auto [i0, i1] = internal::scaled_bessel_i0_i1(y);
    return diff_scale / 30.0 * internal::parallel_shape(y, i0, i1);
  }

  double
  KramersMoyalCoefficients<2>::diffusion_perpendicular(const double c) const
  {
    const double y      = c * c / (4.0 * sigma * sigma);
    const auto [i0, i1] = internal::scaled_bessel_i0_i1(y);
    return diff_scale / 30.0 * internal::perpendicular_shape(y, i0, i1);
  }

  double
  KramersMoyalCoefficients<2>::diffusion_anisotropy(const double c) const
  {
    const double y = c * c / (4.0 * sigma * sigma);
    return 0.75 * diff_scale / (sigma * sigma) * internal::anisotropy_shape(y);
  }

  double
  kramers_moyal_tail_exponent(const PhysicalParameters &p)
  {
    const double k = jump_factor(p);
    if (p.dimension == 3)
      return 3.0 / k + 4.5;
    return 2.5 / k + 3.75;
  }
} // namespace granbath::kernels
