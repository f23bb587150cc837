#pragma once
// The scene's Mesh subsection: what the velocity mesh is sized from
// (meshes/velocity_mesh.h) and whether an evolution follows P with stage
// meshes (solver/adaptive_evolution.h).

#include <string>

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
    /// auto | true | false: evolve on stage meshes that follow the
    /// distribution (solver/adaptive_evolution.h); auto = when the start is far
    /// from the stationary state (far_from_stationary).
    std::string adapt_in_time = "auto";
  };
} // namespace granbath
