#pragma once
// Gas collisions with the exact (all-mass) Kramers-Moyal coefficients, truncated
// at second order (the paper's Eq. (FP) with the coefficients of Eq. (results),
// Appendix; docs/physics.md "Jump moments"):
//   \f$ \partial_t P = -\partial_i (D^{(1)}_i P) + \partial_i\partial_j (D^{(2)}_{ij}
//   P) \f$,
// written in flux form, \f$ J = (D^{(1)} - \nabla\cdot D^{(2)}) P - D^{(2)} \nabla P
// \f$, i.e. drift \f$ A = D^{(1)} - \nabla\cdot D^{(2)} \f$ and diffusion \f$ B =
// D^{(2)} \f$ (physical units; kernels/kramers_moyal.h evaluates D1, D2 and the
// analytic divergence, for a Gaussian gas of mean u and temperature T_g).
//
// The stationary state is not Gaussian: at alpha = 1 it is not the Maxwellian
// for finite M, and its tails are power laws |V - u|^{-p} with
// p = 5/(2k) + 15/4 in 2D, 3/k + 9/2 in 3D, k = (1+alpha) m/(M+m)
// (docs/effect_kramers_moyal.md, docs/theory.md 'Kramers-Moyal tails'). The
// effect therefore asks the solver for a domain sized from its tail
// (EffectProperties::tail_tolerance).
#include <kernels/kramers_moyal.h>
#include <solver/effect.h>

namespace granbath::effects
{
  /// In d = 2 and 3: its coefficients are the kernels' forms of that d
  /// (kernels/kramers_moyal.h, the explicit specialisations for disks and
  /// spheres).
  template <int dim> class KramersMoyalGas : public Effect<dim>
  {
  public:
    static constexpr const char *description =
        "exact (all-mass) Kramers-Moyal drift and diffusion tensor, truncated at "
        "second order (Appendix, Eq. results): non-Gaussian, power-law tails, "
        "domain sized by Effects/Kramers-Moyal/Domain tail tolerance";
    /// \p tail_tolerance: see EffectProperties::tail_tolerance (>= 0; 0 =
    /// Gaussian sizing).
    KramersMoyalGas(const EffectContext &context, double tail_tolerance);

    /// Effects/Kramers-Moyal/Domain tail tolerance.
    static void
    declare_parameters(dealii::ParameterHandler &prm);
    /// Reads the subsection the caller has entered.
    static std::unique_ptr<Effect<dim>>
    create(const EffectContext &context, dealii::ParameterHandler &prm);

    std::string
    name() const override;
    std::string
    summary() const override;
    EffectProperties
    properties() const override
    {
      EffectProperties p;
      p.has_fluxes     = true;
      p.tail_tolerance = tolerance;
      p.tail_parameter = "Effects/Kramers-Moyal/Domain tail tolerance";
      return p;
    }
    double
    energy_rate(const Vec<dim> &velocity) const override;
    void
    add_flux_coefficients(const std::vector<Vec<dim>> &velocities,
                          FluxCoefficients<dim>       &coefficients) const override;

  private:
    kernels::KramersMoyalCoefficients<dim> coefficients;
    double                                 tail_exponent; ///< p, for the summary
    double                                 tolerance;
  };
} // namespace granbath::effects
