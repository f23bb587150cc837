#pragma once
// Gas collisions with the full linear Boltzmann (master-equation) operator,
// all Kramers-Moyal orders at once (docs/physics.md, "The full collision
// operator"):
//   \f$ \partial_t P = \int W(V' \to V) P(V')\, dV' - r(V) P(V) \f$,
// W the exact transition rate density of a Gaussian gas
// (kernels/collision_kernel.h), assembled by solver/jump_assembly.h in the weak
// form that conserves mass by construction. Jumps longer than
// \f$ k(|V - u| + 8\sigma) \f$ are dropped from gain and loss alike: they carry
// at most \f$ e^{-32} + \pi Q(8) = 1.5\cdot 10^{-14} \f$ of the rate, and, being
// the longest jumps, about \f$ n^2 e^{-n^2/2} \f$ (8e-13) of the energy
// exchange. At 7 sigma that share (1e-9) was a floor of -5e-10 in T_tr
// (docs/effect_boltzmann.md, "The reach").
#include <kernels/collision_kernel.h>
#include <kernels/kramers_moyal.h>
#include <solver/effect.h>

namespace granbath::effects
{
  /// In d = 2 and 3: its kernel and moments are the kernels' forms of that d
  /// (hard disks, hard spheres; kernels/collision_kernel.h).
  template <int dim> class BoltzmannGas : public Effect<dim>, private JumpKernel<dim>
  {
  public:
    static constexpr const char *description =
        "the full linear Boltzmann collision operator (the master equation's gain "
        "integral and loss rate with the exact kernel W of a Gaussian gas; no "
        "truncation)";
    /// Reach of the kernel in gas thermal speeds sigma beyond k|V - u|.
    static constexpr double reach_sigmas = 8.0;

    explicit BoltzmannGas(const EffectContext &context);

    std::string
    name() const override;
    std::string
    summary() const override;
    EffectProperties
    properties() const override;
    double
    energy_rate(const Vec<dim> &velocity) const override;
    const JumpKernel<dim> *
    jump_kernel() const override
    {
      return this;
    }

  private:
    double
    rate_density(const Vec<dim> &velocity, const Vec<dim> &jump) const override;
    double
    rate_density_along(const Vec<dim> &velocity,
                       double          q,
                       const Vec<dim> &direction) const override;
    double
    reach(const Vec<dim> &velocity) const override;
    double
    width() const override;
    unsigned int
    angular_points(const Vec<dim> &velocity) const override;
    std::pair<double, double>
    ray_support(const Vec<dim> &velocity, const Vec<dim> &direction) const override;
    std::pair<Vec<dim>, double>
    support_ball(const Vec<dim> &velocity) const override;

    /// |V - u| in gas thermal speeds sigma.
    double
    relative_speed(const Vec<dim> &velocity) const;

    kernels::CollisionKernel<dim>          kernel;
    kernels::KramersMoyalCoefficients<dim> moments;
    Vec<dim>                               u;
  };
} // namespace granbath::effects
