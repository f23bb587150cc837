#pragma once
// The effect interface: one operator term of the intruder's evolution
// equation dP/dt = sum over effects of L_e[P] (docs/architecture.md).
//
// An effect contributes any of three forms, each in physical units, and only
// ever *adds* to what it is given:
//  1. local fluxes: J = A(V) P - B(V) grad P (drift vector A, symmetric
//     diffusion tensor B), L[P] = -div J (add_flux_coefficients);
//  2. a local loss rate: L[P] = -r(V) P (add_loss_rate);
//  3. a nonlocal gain integral: L[P](V) = int W(V' -> V) P(V') dV', either
//     in separable form W(V' -> V) = sum_k target_k(V) source_k(V'), where
//     each target_k is a probability density (integral 1): a jump process
//     that, at the rate source_k(V'), sends the intruder to a velocity drawn
//     from target_k (gain_terms()); mass is conserved when the loss rate
//     equals the sum of the source rates, and the assembler keeps that exact
//     discretely. Or as a general jump kernel of finite reach, gain and loss
//     together (jump_kernel(): L[P] = int W(V' -> V) P(V') dV' - r(V) P(V),
//     r = int W(V -> V') dV'), assembled in the weak form
//     int phi L[P] = int P(V') int W(V' -> V' + D) (phi(V' + D) - phi(V')) dD dV',
//     which conserves mass by construction (solver/jump_assembly.h).
// The assembler (fokker_planck.cc) converts to scaled units, applies the
// choice of unknown (P itself or P over a Gaussian) and builds the discrete
// operator (solver/discrete_operator.h) in one Galerkin loop. Adding an effect
// therefore never touches solver internals: write the class and add one line
// to effect_registry.cc.
//
// Why flux coefficients and not local matrices: all operator terms of the
// Kramers-Moyal family share the same bilinear form, so evaluating their
// coefficients once per quadrature point and integrating once is both cheaper
// and the only way to apply the Gaussian-ratio transform consistently.
//
// An effect also declares its properties (EffectProperties): the solver picks
// the unknown, the preconditioner and the domain sizing from them, never from
// an effect's name.

#include <kernels/gas.h>
#include <kernels/kramers_moyal.h>
#include <kernels/langevin.h>

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace granbath
{
  // The one vector and matrix of the project in d dimensions (kernels/).
  using kernels::Mat;
  using kernels::Mat2;
  using kernels::Vec;
  using kernels::Vec2;

  /// Flux coefficients at a set of points, physical units: J = drift P -
  /// diffusion grad P.
  template <int dim> struct FluxCoefficients
  {
    std::vector<Vec<dim>> drift;
    std::vector<Mat<dim>> diffusion;

    void
    reset(const std::size_t n_points)
    {
      drift.assign(n_points, Vec<dim>{});
      diffusion.assign(n_points, Mat<dim>{});
    }
  };

  /// A distribution the automatic domain must cover: an isotropic Gaussian of
  /// this mean (d components) and temperature (physical units).
  struct CoveredGaussian
  {
    std::vector<double> mean;
    double              temperature;
  };

  /// What the solver may rely on; each effect declares its own.
  struct EffectProperties
  {
    /// Linear drift and constant isotropic diffusion, and nothing else: a
    /// Gaussian start then stays Gaussian (the exact transient exists), and
    /// the Gaussian-ratio unknown makes the discrete equilibrium exact.
    bool ornstein_uhlenbeck = false;
    /// Not Ornstein-Uhlenbeck, but the stationary state has Gaussian tails
    /// near the reference Gaussian G (the full collision operator): with
    /// the Gaussian-ratio unknown h = P/G it stays positive to round-off in
    /// the tails, where the density's polynomials undershoot (docs/theory.md,
    /// "The unknown"). 'auto' takes the ratio when every effect is
    /// Ornstein-Uhlenbeck or has this.
    bool gaussian_tails = false;
    /// Contributes local fluxes (drift or diffusion).
    bool has_fluxes = false;
    /// Contributes a loss rate.
    bool has_loss = false;
    /// Contributes a nonlocal gain integral (gain_terms()).
    bool has_gain = false;
    /// Contributes a general jump kernel, gain and loss (jump_kernel()).
    bool has_jump_kernel = false;
    /// The intruder's temperature relaxes as the Gaussian closure of the
    /// exact collisions with the gas predicts (kernels/gaussian_closure.h),
    /// not at the Langevin rate: the full collision operator. The stage
    /// planner predicts the variance with the closure where any active
    /// effect declares it (meshes/stage_planner.h). The Kramers-Moyal gas
    /// does not: its widths follow the closure too, but the transfers
    /// between its stages are worse with it (largest L2 change of P 0.015
    /// against 0.0049; docs/stability.md, "The stage's weight").
    bool temperature_by_closure = false;
    /// Automatic domain sizing. 0: the stationary state decays like a
    /// Gaussian and 'Mesh/Number of thermal speeds' suffices. A positive
    /// value: the operator has heavier (e.g. power-law) tails, and the
    /// automatic domain must leave out at most this share of <|V - <V>|^4>,
    /// estimated from the zero-flux radial profile of the active effects'
    /// fluxes (FokkerPlanckProblem::tail_radius; needs has_fluxes).
    double tail_tolerance = 0.0;
    /// The scene entry that sets tail_tolerance, e.g. "Effects/Kramers-Moyal/
    /// Domain tail tolerance". In the union of the active effects
    /// (FokkerPlanckProblem::properties()) it is the advice for a domain too
    /// small: "for <effect>, lower <entry>" per heavy-tailed effect.
    std::string tail_parameter;
    /// Further distributions the automatic domain must cover (e.g. the
    /// target of a relaxation kernel).
    std::vector<CoveredGaussian> covered;
  };

  /// One separable term of a gain integral (see the file comment), evaluated
  /// at a set of physical velocities.
  template <int dim> class GainTerm
  {
  public:
    virtual ~GainTerm() = default;
    /// target(V), a probability density in V (physical units, integral 1).
    virtual double
    target(const Vec<dim> &velocity) const = 0;
    /// source(V'), the rate (1/time) at which the intruder leaves V' by this term.
    virtual double
    source(const Vec<dim> &velocity) const = 0;
  };

  /// A jump kernel W(V -> V + D) of finite reach (physical units: rate per
  /// unit d-volume of jumps).
  template <int dim> class JumpKernel
  {
  public:
    virtual ~JumpKernel() = default;
    /// W(V -> V + D).
    virtual double
    rate_density(const Vec<dim> &velocity, const Vec<dim> &jump) const = 0;
    /// W(V -> V + q e) for a jump of length q > 0 along the unit vector e,
    /// which a rule that has them saves recomputing.
    virtual double
    rate_density_along(const Vec<dim> &velocity,
                       const double    q,
                       const Vec<dim> &direction) const
    {
      Vec<dim> jump;
      for (int i = 0; i < dim; ++i)
        jump[i] = q * direction[i];
      return rate_density(velocity, jump);
    }
    /// Jumps from V longer than this carry a negligible share of the rate
    /// (the effect states how small).
    virtual double
    reach(const Vec<dim> &velocity) const = 0;
    /// The length on which W varies along a ray from V (its width in |D|),
    /// which sets the quadrature panels.
    virtual double
    width() const = 0;
    /// Number of angular quadrature points a full circle (d = 2) of jumps of
    /// length up to reach(V) needs for W alone (W is analytic in the angle).
    virtual unsigned int
    angular_points(const Vec<dim> &velocity) const = 0;
    /// The jump lengths [q_min, q_max] along the unit \p direction outside
    /// which W is negligible (the same share of the rate as beyond reach()).
    virtual std::pair<double, double>
    ray_support(const Vec<dim> &velocity, const Vec<dim> &direction) const = 0;

    /// A ball of jumps {D : |D - centre| <= radius} outside which W from V is
    /// negligible (the same share as beyond reach()); the d = 3 rule skips
    /// what lies outside it. By default the ball of radius reach(V).
    virtual std::pair<Vec<dim>, double>
    support_ball(const Vec<dim> &velocity) const
    {
      return {Vec<dim>{}, reach(velocity)};
    }
  };

  /// What an effect may know: the scene's physical constants and derived gas
  /// state, never the FE problem.
  struct EffectContext
  {
    const kernels::PhysicalParameters &physics;
    const kernels::GasState           &gas;
  };

  template <int dim> class Effect
  {
  public:
    virtual ~Effect() = default;

    /// Registry name, e.g. "bath", "langevin".
    virtual std::string
    name() const = 0;

    /// One line for the run summary: what is simulated, with its constants.
    virtual std::string
    summary() const = 0;

    virtual EffectProperties
    properties() const = 0;

    /// This effect's contribution to d<|V|^2>/dt at velocity V (physical units):
    /// int |V'|^2 L[delta_V] = 2 V.D1 + 2 tr D2 for a jump process, e.g.
    /// -2 (gamma_b/M)|V|^2 + 2 d gamma_b T_b/M^2 for the bath. Averaged over the
    /// stationary P the sum over effects vanishes (docs/physics.md, energy balance).
    virtual double
    energy_rate(const Vec<dim> &velocity) const = 0;

    /// Add this effect's drift and diffusion at the given physical velocities
    /// (properties().has_fluxes).
    virtual void
    add_flux_coefficients(const std::vector<Vec<dim>> & /*velocities*/,
                          FluxCoefficients<dim> & /*coefficients*/) const
    {
    }

    /// Add this effect's loss rate r(V) (1/time) at the given physical
    /// velocities (properties().has_loss).
    virtual void
    add_loss_rate(const std::vector<Vec<dim>> & /*velocities*/,
                  std::vector<double> & /*rates*/) const
    {
    }

    /// The separable terms of this effect's gain integral
    /// (properties().has_gain); they live as long as the effect.
    virtual std::vector<const GainTerm<dim> *>
    gain_terms() const
    {
      return {};
    }

    /// The effect's jump kernel (properties().has_jump_kernel), living as
    /// long as the effect; null if none.
    virtual const JumpKernel<dim> *
    jump_kernel() const
    {
      return nullptr;
    }
  };
} // namespace granbath
