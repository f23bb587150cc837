#pragma once
// The unknown the FE problem solves for, P = w h, and the choice of its
// weight w (docs/theory.md, "The unknown").

#include <string>

namespace granbath
{
  enum class Unknown
  {
    density,        ///< the unknown is P
    gaussian_ratio, ///< the unknown is h = P/G, G the scene's Langevin Gaussian
    /// the unknown is h = P/w, w the zero-flux radial profile of the active
    /// effects' fluxes (the exact stationary state of isotropic operators:
    /// the Kramers-Moyal gas at u = 0, with its power-law tails)
    profile_ratio
  };

  /// The scene's word for \p u (Discretization/Unknown).
  constexpr const char *
  unknown_word(const Unknown u)
  {
    return u == Unknown::density          ? "density"
           : u == Unknown::gaussian_ratio ? "gaussian-ratio"
                                          : "profile-ratio";
  }

  /// What the choice of a ratio unknown's weight gave
  /// (FokkerPlanckProblem::weight_choice()); a stage mesh rebuilt from a
  /// checkpoint or replayed by the error estimate takes it back
  /// (MeshDesign::weight), so that its unknown means what the state means.
  enum class WeightChoice
  {
    none,       ///< no choice was made (or, in a design: choose)
    stationary, ///< the Gaussian ratio with the stationary Langevin Gaussian
    own,        ///< the Gaussian ratio with the run's (or stage's) own Gaussian
    profile,    ///< the profile ratio
    density     ///< 'auto' gave way to the density
  };

  /// The word of \p c in summaries and checkpoints ("" for none).
  const char *
  weight_choice_word(WeightChoice c);

  /// The choice named by \p word (weight_choice_word()); throws a one-line
  /// dealii::ExcMessage for a word it does not know (a damaged checkpoint).
  WeightChoice
  parse_weight_choice(const std::string &word);
} // namespace granbath
