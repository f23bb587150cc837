#include "collision_kernel.h"

#include <cmath>
#include <stdexcept>

namespace granbath::kernels
{
  CollisionKernel<2>::CollisionKernel(const PhysicalParameters &p, const GasState &gas)
  {
    if (p.dimension != 2)
      throw std::invalid_argument(
          "CollisionKernel<2>: the exact kernel is implemented for dimension = 2 only");
    if (!(gas.T_g > 0.0) || !(p.gas_mass > 0.0) || !(gas.chi > 0.0))
      throw std::invalid_argument("CollisionKernel<2>: needs a gas temperature, gas "
                                  "mass and collision prefactor > 0");
    u            = p.gas_mean<2>();
    sigma_       = std::sqrt(gas.T_g / p.gas_mass);
    k            = kernels::jump_factor(p);
    w_max        = gas.chi / (k * k * std::sqrt(2.0 * M_PI) * sigma_);
    half_over_s2 = 0.5 / (sigma_ * sigma_);
  }

  double
  CollisionKernel<2>::along(const double b, const double q) const
  {
    // (c.D + q^2/k)^2/q^2 written as (b + q/k)^2: no 0/0 as q -> 0. Where
    // b ~ -q/k (the circle of jumps off a grain at rest) the sum cancels, but
    // only on the scale of |c|, far below sigma in the exponent's units.
    const double t = b + q / k;
    return w_max * std::exp(-t * t * half_over_s2);
  }

  double
  CollisionKernel<2>::rate_density(const Vec2 &V, const Vec2 &D) const
  {
    const double cx = V[0] - u[0], cy = V[1] - u[1];
    const double q = std::hypot(D[0], D[1]);
    if (q == 0.0)
    {
      // Measure-zero point where W has no limit: the average over directions,
      // W_max e^{-y} I0(y) (see the header).
      const double y = (cx * cx + cy * cy) * 0.5 * half_over_s2;
      return w_max * internal::scaled_bessel_i0_i1(y)[0];
    }
    // D/q loses relative accuracy once q is subnormal; the direction is scale
    // free, so normalise an exactly rescaled copy (2^600 is exact in binary).
    const double scale = q < 0x1p-900 ? 0x1p600 : 1.0;
    const double dx = D[0] * scale, dy = D[1] * scale;
    const double b = (cx * dx + cy * dy) / std::hypot(dx, dy);
    return along(b, q);
  }

  double
  CollisionKernel<2>::rate_density_polar(const Vec2  &V,
                                         const double q,
                                         const double theta) const
  {
    const double b = (V[0] - u[0]) * std::cos(theta) + (V[1] - u[1]) * std::sin(theta);
    return along(b, q);
  }

  double
  CollisionKernel<2>::max_rate_density() const
  {
    return w_max;
  }

  double
  CollisionKernel<2>::reach(const Vec2 &V, const double n_sigmas) const
  {
    return k * (std::hypot(V[0] - u[0], V[1] - u[1]) + n_sigmas * sigma_);
  }

  double
  CollisionKernel<2>::reach_tail_bound(const double n_sigmas)
  {
    // Q(n) = erfc(n/sqrt 2)/2.
    return std::exp(-0.5 * n_sigmas * n_sigmas) +
           0.5 * M_PI * std::erfc(n_sigmas / std::sqrt(2.0));
  }

  double
  CollisionKernel<2>::jump_factor() const
  {
    return k;
  }

  double
  CollisionKernel<2>::sigma() const
  {
    return sigma_;
  }
} // namespace granbath::kernels
