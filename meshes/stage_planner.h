#pragma once
// The stage planner of a mesh that follows the distribution
// (solver/adaptive_evolution.h; docs/stability.md, "A mesh that follows the
// distribution"): where the mean and the variance of P are predicted to be
// after a time, and how long a stage may run before its mesh no longer fits.
//
// In scaled units (velocity over the reference thermal speed, time over the
// relaxation time M/Gamma) the Langevin relaxation reads
//   \f$ \mu(t) = \mu_\infty + (\mu_0 - \mu_\infty) e^{-t} \f$,
//   \f$ \sigma^2(t) = 1 + (\sigma^2_0 - 1) e^{-2t} \f$.
// Where the active effects declare that the intruder's temperature follows
// the Gaussian closure of the exact collisions
// (EffectProperties::temperature_by_closure; kernels/gaussian_closure.h) the
// variance follows \f$ dT/dt = F(T) \f$ instead: at M = 2 the temperature
// relaxes at 1.21 Gamma/M, not 2, and the Langevin prediction designs stage
// meshes for where P is not yet.

#include <kernels/gas.h>

#include <array>

namespace granbath::meshes
{
  /// (mean_1, ..., mean_d, variance) of P, scaled units.
  template <int dim> using Moments = std::array<double, dim + 1>;

  /// How far a stage may carry the distribution before the next mesh.
  struct StageLimits
  {
    /// Largest predicted growth of the width over a stage (a factor).
    double max_width_ratio = 2.0;
    /// Largest predicted shrinking of the width over a stage (a factor). A
    /// stage far from the stationary state takes its own Gaussian weight,
    /// 1.25 times the wider end's variance (solver/fokker_planck.h); when the
    /// width shrinks by r over the stage, h = P/w ends with a Gaussian tail of
    /// variance s_end / (1 - 1/(1.25 r^2)): 1.25 s_end for r = 2, hardly
    /// flatter than P (min P = -1.5e-7 max P at T0 = 50), 1.67 s_end for
    /// r = 1.41 (-1.5e-9; docs/stability.md, "Positivity far from the stationary
    /// state").
    double max_narrowing_ratio = 1.41;
    /// Largest predicted shift of the mean over a stage, in thermal speeds of
    /// the narrower of the two ends.
    double max_mean_shift = 4.0;
  };

  /// The predicted moments after a time (see the file comment).
  class MomentPrediction
  {
  public:
    /// \p T_ref and \p relaxation_time: the scaling's reference temperature
    /// and time; \p by_closure: the variance follows the Gaussian closure of
    /// the collisions with the gas (and the bath if \p bath).
    MomentPrediction(const kernels::PhysicalParameters &physics,
                     const kernels::GasState           &gas,
                     bool                               bath,
                     double                             T_ref,
                     double                             relaxation_time,
                     bool                               by_closure);

    /// The moments \p dt after \p now, relaxing to \p stationary (n = d + 1
    /// entries, deduced). Instantiated for d = 2.
    template <std::size_t n>
    std::array<double, n>
    operator()(const std::array<double, n> &now,
               const std::array<double, n> &stationary,
               double                       dt) const;

  private:
    /// The closure's scaled variance after \p dt from \p v.
    double
    closure_variance(double v, double dt) const;

    kernels::PhysicalParameters physics;
    kernels::GasState           gas;
    bool                        bath;
    bool                        by_closure;
    double                      T_ref;
    double                      tau;
    double                      v_stationary = 1; ///< the closure's root, scaled
  };

  /// The longest stage (at most \p remaining) over which the predicted width
  /// changes by at most the limits' ratios and the mean moves by at most
  /// their shift; near the stationary state a last stage starts where the
  /// prediction gets near it (n = d + 1 entries, deduced). Instantiated for
  /// d = 2.
  template <std::size_t n>
  double
  stage_length(const std::array<double, n> &now,
               const std::array<double, n> &stationary,
               double                       remaining,
               const StageLimits           &limits,
               const MomentPrediction      &predict);
} // namespace granbath::meshes
