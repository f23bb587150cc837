#include <meshes/point_locator.h>

#include <deal.II/base/exceptions.h>

#include <algorithm>

namespace granbath::meshes
{
  template <int dim>
  TensorProductLocator<dim>::TensorProductLocator(
      const dealii::DoFHandler<dim> &dof_handler)
  {
    // Vertex 0 is a cell's lowest corner and the last vertex its highest
    // (deal.II's lexicographic vertex numbering of a box).
    constexpr unsigned int top = dealii::GeometryInfo<dim>::vertices_per_cell - 1;
    for (const auto &cell : dof_handler.active_cell_iterators())
      for (unsigned int d = 0; d < dim; ++d)
      {
        axes[d].push_back(cell->vertex(0)[d]);
        axes[d].push_back(cell->vertex(top)[d]);
      }
    std::size_t n_cells = 1;
    for (auto &axis : axes)
    {
      std::sort(axis.begin(), axis.end());
      axis.erase(std::unique(axis.begin(), axis.end()), axis.end());
      n_cells *= axis.size() - 1;
    }
    Assert(n_cells == dof_handler.get_triangulation().n_active_cells(),
           dealii::ExcMessage("the velocity mesh is not a tensor product"));
    cell_list.resize(n_cells);
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      std::size_t index = 0, stride = 1;
      for (unsigned int d = 0; d < dim; ++d)
      {
        const auto &axis = axes[d];
        index +=
            stride * (std::lower_bound(axis.begin(), axis.end(), cell->vertex(0)[d]) -
                      axis.begin());
        stride *= axis.size() - 1;
      }
      cell_list[index] = cell;
    }
  }

  template <int dim>
  std::optional<typename TensorProductLocator<dim>::Location>
  TensorProductLocator<dim>::locate(const dealii::Point<dim> &v) const
  {
    std::size_t index = 0, stride = 1;
    for (unsigned int d = 0; d < dim; ++d)
    {
      const auto &axis = axes[d];
      if (!(v[d] >= axis.front() && v[d] <= axis.back()))
        return std::nullopt;
      const auto upper = std::upper_bound(axis.begin(), axis.end(), v[d]);
      index +=
          stride * (std::min<std::size_t>(upper - axis.begin(), axis.size() - 1) - 1);
      stride *= axis.size() - 1;
    }
    constexpr unsigned int   top  = dealii::GeometryInfo<dim>::vertices_per_cell - 1;
    const auto              &cell = cell_list[index];
    const dealii::Point<dim> lo = cell->vertex(0), hi = cell->vertex(top);
    Location                 where{static_cast<unsigned int>(index), {}};
    for (unsigned int d = 0; d < dim; ++d)
      where.unit[d] = (v[d] - lo[d]) / (hi[d] - lo[d]);
    return where;
  }

  template <int dim>
  std::array<std::array<double, 2>, dim>
  TensorProductLocator<dim>::box() const
  {
    std::array<std::array<double, 2>, dim> b{};
    for (unsigned int d = 0; d < dim; ++d)
      b[d] = {{axes[d].front(), axes[d].back()}};
    return b;
  }

  template class TensorProductLocator<2>;
  template class TensorProductLocator<3>;
} // namespace granbath::meshes
