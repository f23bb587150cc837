// The hard-sphere (d = 3) collision kernel; the derivation is in collision_kernel.h.
#include "collision_kernel.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace granbath::kernels
{
  CollisionKernel<3>::CollisionKernel(const PhysicalParameters &p, const GasState &gas)
  {
    if (p.dimension != 3)
      throw std::invalid_argument(
          "CollisionKernel<3>: the parameters are not three-dimensional");
    if (!(gas.T_g > 0.0) || !(p.gas_mass > 0.0) || !(gas.chi > 0.0))
      throw std::invalid_argument("CollisionKernel<3>: needs a gas temperature, gas "
                                  "mass and collision prefactor > 0");
    u            = p.gas_mean<3>();
    sigma_       = std::sqrt(gas.T_g / p.gas_mass);
    k            = kernels::jump_factor(p);
    qw_max       = gas.chi / (k * k * std::sqrt(2.0 * M_PI) * sigma_);
    half_over_s2 = 0.5 / (sigma_ * sigma_);
  }

  double
  CollisionKernel<3>::along(const double b, const double q) const
  {
    // As in d = 2: (b + q/k)^2 has no 0/0 as q -> 0.
    const double t = b + q / k;
    return qw_max * std::exp(-t * t * half_over_s2);
  }

  double
  CollisionKernel<3>::rate_density(const Vec<3> &V, const Vec<3> &D) const
  {
    const double q = std::hypot(D[0], D[1], D[2]);
    if (q == 0.0)
      return std::numeric_limits<double>::infinity();
    // D/q loses relative accuracy once q is subnormal; the direction is scale
    // free, so normalise an exactly rescaled copy (2^600 is exact in binary).
    const double scale = q < 0x1p-900 ? 0x1p600 : 1.0;
    Vec<3>       d{};
    for (int i = 0; i < 3; ++i)
      d[i] = D[i] * scale;
    const double n = std::hypot(d[0], d[1], d[2]);
    double       b = 0;
    for (int i = 0; i < 3; ++i)
      b += (V[i] - u[i]) * d[i];
    return along(b / n, q) / q;
  }

  double
  CollisionKernel<3>::q_rate_density(const Vec<3> &V,
                                     const double  q,
                                     const Vec<3> &direction) const
  {
    double b = 0;
    for (int i = 0; i < 3; ++i)
      b += (V[i] - u[i]) * direction[i];
    return along(b, q);
  }

  double
  CollisionKernel<3>::rate_density_spherical(const Vec<3> &V,
                                             const double  q,
                                             const Vec<3> &direction) const
  {
    if (q == 0.0)
      return std::numeric_limits<double>::infinity();
    return q_rate_density(V, q, direction) / q;
  }

  double
  CollisionKernel<3>::max_q_rate_density() const
  {
    return qw_max;
  }

  double
  CollisionKernel<3>::reach(const Vec<3> &V, const double n_sigmas) const
  {
    return k * (std::hypot(V[0] - u[0], V[1] - u[1], V[2] - u[2]) + n_sigmas * sigma_);
  }

  double
  CollisionKernel<3>::reach_tail_bound(const double n_sigmas)
  {
    // 4 Q(n) = 2 erfc(n/sqrt 2).
    return std::exp(-0.5 * n_sigmas * n_sigmas) +
           2.0 * std::erfc(n_sigmas / std::sqrt(2.0));
  }

  double
  CollisionKernel<3>::jump_factor() const
  {
    return k;
  }

  double
  CollisionKernel<3>::sigma() const
  {
    return sigma_;
  }
} // namespace granbath::kernels
