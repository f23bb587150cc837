#pragma once
// The effect interface: one operator term of the Fokker-Planck equation.
//
// Every effect contributes to the probability flux J = A(V) P - B(V) grad P in
// physical units (A: drift vector, B: symmetric diffusion tensor), so that
// dP/dt = -div J. Effects only ever *add* to the coefficient arrays at the
// quadrature points they are given; the assembler (fokker_planck.cc) converts
// to scaled units, applies the choice of unknown (P itself or P over a Gaussian)
// and builds the matrices in a single Galerkin loop. Adding an effect therefore
// never touches solver internals: write the class and add one line to
// effect_registry.cc.
//
// Why flux coefficients and not local matrices: all operator terms of the
// Kramers-Moyal family share the same bilinear form, so evaluating their
// coefficients once per quadrature point and integrating once is both cheaper
// and the only way to apply the Gaussian-ratio transform consistently.

#include <kernels/gas.h>
#include <kernels/langevin.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace granbath
{
  using Vec2 = std::array<double, 2>;
  using Mat2 = std::array<std::array<double, 2>, 2>;

  /// Flux coefficients at a set of points, physical units: J = drift P - diffusion grad
  /// P.
  struct FluxCoefficients
  {
    std::vector<Vec2> drift;
    std::vector<Mat2> diffusion;

    void
    reset(const std::size_t n_points)
    {
      drift.assign(n_points, Vec2{{0.0, 0.0}});
      diffusion.assign(n_points, Mat2{{{{0.0, 0.0}}, {{0.0, 0.0}}}});
    }
  };

  /// What an effect may know: the scene's physical constants and derived gas
  /// state, never the FE problem.
  struct EffectContext
  {
    const kernels::PhysicalParameters &physics;
    const kernels::GasState           &gas;
  };

  class Effect
  {
  public:
    virtual ~Effect() = default;

    /// Registry name, e.g. "bath", "langevin".
    virtual std::string
    name() const = 0;

    /// One line for the run summary: what is simulated, with its constants.
    virtual std::string
    summary() const = 0;

    /// True when the term is an Ornstein-Uhlenbeck operator (linear drift,
    /// constant isotropic diffusion): a Gaussian start then stays Gaussian and
    /// the solver can compare with the exact transient.
    virtual bool
    is_ornstein_uhlenbeck() const = 0;

    /// This effect's contribution to d<|V|^2>/dt at velocity V (physical units):
    /// int |V'|^2 L[delta_V] = 2 V.D1 + 2 tr D2 for a jump process, e.g.
    /// -2 (gamma_b/M)|V|^2 + 2 d gamma_b T_b/M^2 for the bath. Averaged over the
    /// stationary P the sum over effects vanishes (PHYSICS.md energy balance).
    virtual double
    energy_rate(const Vec2 &velocity) const = 0;

    /// Add this effect's drift and diffusion at the given physical velocities.
    virtual void
    add_flux_coefficients(const std::vector<Vec2> &velocities,
                          FluxCoefficients        &coefficients) const = 0;

    /// Automatic domain sizing. 0 (the default): the stationary state decays
    /// like a Gaussian and 'Mesh/Number of thermal speeds' suffices. A positive
    /// value: the operator has heavier (e.g. power-law) tails, and the automatic
    /// domain must leave out at most this share of <|V - <V>|^4>, the moment
    /// behind a2; the solver estimates it from the zero-flux radial profile of
    /// all active effects (FokkerPlanckProblem::setup_mesh).
    virtual double
    tail_tolerance() const
    {
      return 0.0;
    }
  };
} // namespace granbath
