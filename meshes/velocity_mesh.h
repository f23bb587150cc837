#pragma once
// Velocity-space meshes in scaled units (velocity over the reference thermal
// speed sqrt(T_ref/M)), sized from the scene's physics.
//
// A square (or rectangle) domain covering both the stationary distribution and
// the initial condition; a uniform core of the requested resolution, and,
// beyond it, cells growing geometrically by the grading ratio so that far
// regions (the power-law tails of truncated Kramers-Moyal operators) are cheap.

#include <meshes/mesh_settings.h>

#include <deal.II/grid/tria.h>

#include <array>
#include <optional>
#include <vector>

namespace granbath::meshes
{
  /// One axis: domain [lower, upper], uniform cells of width \p cell_width on
  /// [core_lower, core_upper], geometric growth by \p grading outside.
  struct AxisLayout
  {
    double lower;
    double upper;
    double core_lower;
    double core_upper;
    double cell_width;
    double grading;
  };

  /// Cell widths along one axis, from lower to upper; they sum to upper-lower.
  std::vector<double>
  cell_widths(const AxisLayout &axis);

  /// Automatic domain: for each of the \p dim axes, the union of
  /// [mean -/+ n_sigmas * width] over the given (mean_1, ..., mean_dim,
  /// thermal speed) tuples, all in scaled units. Instantiated for 2 and 3.
  template <int dim>
  std::array<std::array<double, 2>, dim>
  covering_box(const std::vector<std::array<double, dim + 1>> &covered,
               double                                          n_sigmas);

  /// The axes of the velocity mesh for the scene's Mesh settings \p m, all
  /// in scaled units. The domain: \p centre +- Domain half width if set,
  /// else the box covering Number of thermal speeds of every distribution
  /// in \p covered ((mean_1, ..., mean_dim, thermal speed) each), widened to
  /// \p centre +- \p tail_radius where heavy tails need it. The uniform core:
  /// \p centre +- Core half width if set, else the box covering Core thermal
  /// speeds of the same distributions. Its cells resolve the narrowest of
  /// them with Cells per thermal speed, and the reference width 1 as well
  /// where \p resolve_reference (the scene's static mesh; a stage mesh
  /// resolves only what it covers, so a hot stage gets cells as wide as its
  /// own narrowest width). Instantiated for 2 and 3.
  template <int dim>
  std::array<AxisLayout, dim>
  velocity_axes(const MeshSettings                             &m,
                const std::array<double, dim>                  &centre,
                const std::vector<std::array<double, dim + 1>> &covered,
                std::optional<double>                           tail_radius,
                bool                                            resolve_reference);

  /// The tensor-product mesh of \p axes (subdivided_hyper_rectangle).
  /// Instantiated for 2 and 3.
  template <int dim>
  void
  make_velocity_mesh(dealii::Triangulation<dim>        &triangulation,
                     const std::array<AxisLayout, dim> &axes);
} // namespace granbath::meshes
