#pragma once
// The scene's Mesh subsection: what the velocity mesh is sized from
// (meshes/velocity_mesh.h) and whether an evolution follows P with stage
// meshes (solver/adaptive_evolution.h). Declares and parses its own
// subsection.

#include <kernels/choice.h>

#include <string>

namespace dealii
{
  class ParameterHandler;
}

namespace granbath
{
  struct MeshSettings
  {
    double half_width;              ///< in reference thermal speeds; 0 = automatic
    double n_sigmas;                ///< automatic sizing: thermal speeds covered
    double cells_per_thermal_speed; ///< in the core of the mesh
    double grading;         ///< growth ratio of cells beyond the core (1 = uniform)
    double core_half_width; ///< uniform core; 0 = automatic
    double core_sigmas;     ///< automatic core: thermal speeds covered
    /// A user-set half width whose boundary shell holds too much of the
    /// answer is an error unless this is true (then a warning).
    bool accept_truncated_domain = false;
    /// Evolve on stage meshes that follow the distribution
    /// (solver/adaptive_evolution.h); automatic = when the start is far
    /// from the stationary state (far_from_stationary).
    enum class AdaptInTime
    {
      automatic,
      on,
      off
    };
    static constexpr ChoiceTable<AdaptInTime, 3> adapt_in_time_words{
        {{AdaptInTime::automatic, "auto"},
         {AdaptInTime::on, "true"},
         {AdaptInTime::off, "false"}}};
    AdaptInTime adapt_in_time = AdaptInTime::automatic;

    /// Declare subsection Mesh in \p prm.
    static void
    declare_parameters(dealii::ParameterHandler &prm);
    /// Read subsection Mesh of \p prm (declared by declare_parameters).
    void
    parse_parameters(dealii::ParameterHandler &prm);
  };
} // namespace granbath
