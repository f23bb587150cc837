#include "boltzmann_gas.h"

#include <cmath>
#include <sstream>

namespace granbath::effects
{
  template <int dim>
  BoltzmannGas<dim>::BoltzmannGas(const EffectContext &context)
      : kernel(context.physics, context.gas), moments(context.physics, context.gas),
        u(context.physics.gas_mean<dim>())
  {
  }

  template <int dim>
  std::string
  BoltzmannGas<dim>::name() const
  {
    return "boltzmann";
  }

  template <int dim>
  std::string
  BoltzmannGas<dim>::summary() const
  {
    std::ostringstream s;
    s << "boltzmann gas (exact collision kernel W): jump factor k = "
      << kernel.jump_factor() << ", kernel width k sigma = " << width();
    // The 3D kernel has a 1/q singularity: its bound is that of q W.
    if constexpr (dim == 2)
      s << ", W_max = " << kernel.max_rate_density();
    else
      s << ", max of q W = " << kernel.max_q_rate_density();
    s << ", collision rate at V = u: " << moments.collision_rate(u);
    return s.str();
  }

  template <int dim>
  EffectProperties
  BoltzmannGas<dim>::properties() const
  {
    EffectProperties p;
    p.has_jump_kernel        = true;
    p.temperature_by_closure = true;
    // The exact stationary states are Maxwellians (alpha = 1, or no bath)
    // or near them (a2 ~ 1e-3): Gaussian tails.
    p.gaussian_tails = true;
    return p;
  }

  template <int dim>
  double
  BoltzmannGas<dim>::energy_rate(const Vec<dim> &velocity) const
  {
    // With the exact moments of W.
    return kernels::energy_rate(velocity, moments(velocity));
  }

  template <int dim>
  double
  BoltzmannGas<dim>::rate_density(const Vec<dim> &velocity, const Vec<dim> &jump) const
  {
    return kernel.rate_density(velocity, jump);
  }

  template <int dim>
  double
  BoltzmannGas<dim>::rate_density_along(const Vec<dim> &velocity,
                                        const double    q,
                                        const Vec<dim> &direction) const
  {
    if constexpr (dim == 3)
      return kernel.rate_density_spherical(velocity, q, direction);
    else
      return JumpKernel<dim>::rate_density_along(velocity, q, direction);
  }

  template <int dim>
  double
  BoltzmannGas<dim>::reach(const Vec<dim> &velocity) const
  {
    return kernel.reach(velocity, reach_sigmas);
  }

  template <int dim>
  double
  BoltzmannGas<dim>::width() const
  {
    return kernel.jump_factor() * kernel.sigma();
  }

  template <int dim>
  double
  BoltzmannGas<dim>::relative_speed(const Vec<dim> &velocity) const
  {
    if constexpr (dim == 2)
      return std::hypot(velocity[0] - u[0], velocity[1] - u[1]) / kernel.sigma();
    else
      return std::hypot(velocity[0] - u[0], velocity[1] - u[1], velocity[2] - u[2]) /
             kernel.sigma();
  }

  template <int dim>
  std::pair<double, double>
  BoltzmannGas<dim>::ray_support(const Vec<dim> &velocity,
                                 const Vec<dim> &direction) const
  {
    // Along D = q e, W = W_max exp(-(b + q/k)^2/(2 sigma^2)), b = c.e: outside
    // |b + q/k| <= reach_sigmas sigma it is below exp(-reach_sigmas^2/2) W_max.
    double b = 0;
    for (int i = 0; i < dim; ++i)
      b += (velocity[i] - u[i]) * direction[i];
    const double k = kernel.jump_factor(), s = reach_sigmas * kernel.sigma();
    return {std::max(0.0, k * (-b - s)), std::max(0.0, k * (-b + s))};
  }

  template <int dim>
  std::pair<Vec<dim>, double>
  BoltzmannGas<dim>::support_ball(const Vec<dim> &velocity) const
  {
    // |b + q/k| <= s (ray_support) times q reads |D + k c/2|^2 <= k^2 |c|^2/4
    // + k s q, and q <= k(|c| + s): the ball of centre -k c/2 and radius
    // k(|c|/2 + s), inside the reach's ball.
    const double k = kernel.jump_factor(), s = reach_sigmas * kernel.sigma();
    Vec<dim>     centre;
    for (int i = 0; i < dim; ++i)
      centre[i] = -0.5 * k * (velocity[i] - u[i]);
    return {centre, k * (0.5 * relative_speed(velocity) * kernel.sigma() + s)};
  }

  template <int dim>
  unsigned int
  BoltzmannGas<dim>::angular_points(const Vec<dim> &velocity) const
  {
    // At fixed |D| = k sigma a the exponent is -(x cos(phi) + a)^2/2, x =
    // |V - u|/sigma: Fourier coefficients in phi fall like exp(-m^2/(2 z)),
    // z = x^2 + a x, so sqrt(80 z) + 24 points over the circle reach round-off
    // for W alone (kernels/collision_kernel.h and its test). The d = 3 rule
    // does not use it.
    const double x = relative_speed(velocity);
    const double a = x + reach_sigmas;
    return static_cast<unsigned int>(std::sqrt(80.0 * (x * x + a * x))) + 24;
  }

  template class BoltzmannGas<2>;
  template class BoltzmannGas<3>;
} // namespace granbath::effects
