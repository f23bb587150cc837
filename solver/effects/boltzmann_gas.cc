#include "boltzmann_gas.h"

#include <cmath>
#include <sstream>

namespace granbath::effects
{
  BoltzmannGas::BoltzmannGas(const EffectContext &context)
      : kernel(context.physics, context.gas), moments(context.physics, context.gas),
        u(context.physics.gas_mean<2>())
  {
  }

  std::string
  BoltzmannGas::name() const
  {
    return "boltzmann";
  }

  std::string
  BoltzmannGas::summary() const
  {
    std::ostringstream s;
    s << "boltzmann gas (exact collision kernel W): jump factor k = "
      << kernel.jump_factor() << ", kernel width k sigma = " << width()
      << ", W_max = " << kernel.max_rate_density()
      << ", collision rate at V = u: " << moments.collision_rate(u);
    return s.str();
  }

  EffectProperties
  BoltzmannGas::properties() const
  {
    EffectProperties p;
    p.has_jump_kernel        = true;
    p.temperature_by_closure = true;
    // The exact stationary states are Maxwellians (alpha = 1, or no bath)
    // or near them (a2 ~ 1e-3): Gaussian tails.
    p.gaussian_tails = true;
    return p;
  }

  double
  BoltzmannGas::energy_rate(const Vec2 &velocity) const
  {
    // With the exact moments of W.
    return kernels::energy_rate(velocity, moments(velocity));
  }

  double
  BoltzmannGas::rate_density(const Vec2 &velocity, const Vec2 &jump) const
  {
    return kernel.rate_density(velocity, jump);
  }

  double
  BoltzmannGas::reach(const Vec2 &velocity) const
  {
    return kernel.reach(velocity, reach_sigmas);
  }

  double
  BoltzmannGas::width() const
  {
    return kernel.jump_factor() * kernel.sigma();
  }

  std::pair<double, double>
  BoltzmannGas::ray_support(const Vec2 &velocity, const Vec2 &direction) const
  {
    // Along D = q e, W = W_max exp(-(b + q/k)^2/(2 sigma^2)), b = c.e: outside
    // |b + q/k| <= reach_sigmas sigma it is below exp(-reach_sigmas^2/2) W_max.
    const double b =
        (velocity[0] - u[0]) * direction[0] + (velocity[1] - u[1]) * direction[1];
    const double k = kernel.jump_factor(), s = reach_sigmas * kernel.sigma();
    return {std::max(0.0, k * (-b - s)), std::max(0.0, k * (-b + s))};
  }

  unsigned int
  BoltzmannGas::angular_points(const Vec2 &velocity) const
  {
    // At fixed |D| = k sigma a the exponent is -(x cos(phi) + a)^2/2, x =
    // |V - u|/sigma: Fourier coefficients in phi fall like exp(-m^2/(2 z)),
    // z = x^2 + a x, so sqrt(80 z) + 24 points over the circle reach round-off
    // for W alone (kernels/collision_kernel.h and its test).
    const double x =
        std::hypot(velocity[0] - u[0], velocity[1] - u[1]) / kernel.sigma();
    const double a = x + reach_sigmas;
    return static_cast<unsigned int>(std::sqrt(80.0 * (x * x + a * x))) + 24;
  }
} // namespace granbath::effects
