#pragma once
// The cell of a velocity mesh that holds a point.
//
// The velocity meshes are tensor products of graded axes
// (meshes::make_velocity_mesh): every cell is an axis-aligned box, so the
// sorted distinct vertex coordinates of each axis index the cells, a point's
// cell is one binary search per axis, and the map to the unit cell is affine
// per axis, x_unit = (x - lo) / (hi - lo). deal.II's GridTools::
// find_active_cell_around_point would search the general (curved, refined)
// case, at a cost per point that grows with the mesh.

#include <deal.II/base/point.h>
#include <deal.II/dofs/dof_handler.h>

#include <array>
#include <optional>
#include <vector>

namespace granbath::meshes
{
  template <int dim> class TensorProductLocator
  {
  public:
    using Cell = typename dealii::DoFHandler<dim>::active_cell_iterator;

    /// Indexes the active cells of \p dof_handler's mesh, which must be a
    /// tensor product of axis-aligned boxes (asserted).
    explicit TensorProductLocator(const dealii::DoFHandler<dim> &dof_handler);

    /// A point's cell (its linear index into cells()) and its coordinates
    /// in that cell's unit box.
    struct Location
    {
      unsigned int       index;
      dealii::Point<dim> unit;
    };

    /// The cell [x_i, x_{i+1}] per axis that holds \p v; on a face shared by
    /// two cells the upper one, on the domain's upper face the last one.
    /// Empty outside the domain.
    std::optional<Location>
    locate(const dealii::Point<dim> &v) const;

    /// The active cells by linear index (axis 0 fastest).
    const std::vector<Cell> &
    cells() const
    {
      return cell_list;
    }

    /// The domain per axis, {lowest, highest} vertex coordinate.
    std::array<std::array<double, 2>, dim>
    box() const;

  private:
    std::array<std::vector<double>, dim> axes; ///< distinct vertex coordinates, sorted
    std::vector<Cell>                    cell_list;
  };
} // namespace granbath::meshes
