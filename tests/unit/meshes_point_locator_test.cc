// The point locator of the tensor-product velocity meshes
// (meshes/point_locator.h) against deal.II's general search
// (GridTools::find_active_cell_around_point) on a graded mesh: the same cell
// for points inside cells, a cell that holds the point on faces and corners,
// unit coordinates that map back to the point, nothing outside the domain.
#include <meshes/point_locator.h>
#include <meshes/velocity_mesh.h>

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/mapping_q1.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria.h>

#include <gtest/gtest.h>

#include <random>

using namespace granbath;

namespace
{
  struct GradedMesh
  {
    dealii::Triangulation<2> tria;
    dealii::FE_Q<2>          fe{2};
    dealii::DoFHandler<2>    dofs{tria};

    GradedMesh()
    {
      // An off-centre core with cells growing by 1.3 beyond it: unequal
      // widths on both axes.
      const meshes::AxisLayout x{-7.0, 9.0, -2.0, 3.0, 0.5, 1.3};
      const meshes::AxisLayout y{-4.0, 6.0, -1.0, 1.5, 0.25, 1.5};
      meshes::make_velocity_mesh<2>(tria, {{x, y}});
      dofs.distribute_dofs(fe);
    }
  };
} // namespace

TEST(TensorProductLocator, FindsTheCellDealIIFindsAndMapsBack)
{
  GradedMesh                             mesh;
  const meshes::TensorProductLocator<2>  locator(mesh.dofs);
  std::mt19937                           random(7);
  std::uniform_real_distribution<double> ux(-7.0, 9.0), uy(-4.0, 6.0);
  const dealii::MappingQ1<2>             mapping;
  EXPECT_EQ(locator.cells().size(), mesh.tria.n_active_cells());
  for (unsigned int k = 0; k < 2000; ++k)
  {
    const dealii::Point<2> v(ux(random), uy(random));
    const auto             where = locator.locate(v);
    ASSERT_TRUE(where.has_value());
    const auto found =
        dealii::GridTools::find_active_cell_around_point(mapping, mesh.dofs, v);
    EXPECT_EQ(locator.cells()[where->index], found.first);
    for (unsigned int d = 0; d < 2; ++d)
    {
      EXPECT_NEAR(where->unit[d], found.second[d], 1e-12);
      EXPECT_GE(where->unit[d], 0.0);
      EXPECT_LE(where->unit[d], 1.0);
    }
  }
}

TEST(TensorProductLocator, VerticesTheUpperEdgeAndOutside)
{
  GradedMesh                            mesh;
  const meshes::TensorProductLocator<2> locator(mesh.dofs);
  // Every vertex lies in the cell it is assigned to (shared vertices: the
  // upper cell, the domain's upper corner: the last cell).
  for (const auto &v : mesh.tria.get_vertices())
  {
    const auto where = locator.locate(v);
    ASSERT_TRUE(where.has_value());
    EXPECT_TRUE(locator.cells()[where->index]->point_inside(v));
  }
  // The box is the extreme vertex coordinates (the graded widths sum to
  // the axis only to round-off).
  std::array<std::array<double, 2>, 2> extremes{{{{1e300, -1e300}}, {{1e300, -1e300}}}};
  for (const auto &v : mesh.tria.get_vertices())
    for (unsigned int d = 0; d < 2; ++d)
      extremes[d] = {{std::min(extremes[d][0], v[d]), std::max(extremes[d][1], v[d])}};
  EXPECT_EQ(locator.box(), extremes);
  EXPECT_NEAR(extremes[0][1], 9.0, 1e-12);
  EXPECT_NEAR(extremes[1][1], 6.0, 1e-12);
  // The domain's upper corner belongs to the last cell, at its unit corner.
  const auto corner = locator.locate(dealii::Point<2>(extremes[0][1], extremes[1][1]));
  ASSERT_TRUE(corner.has_value());
  EXPECT_EQ(corner->index, locator.cells().size() - 1);
  EXPECT_EQ(corner->unit[0], 1.0);
  EXPECT_EQ(corner->unit[1], 1.0);
  for (const auto &outside : {dealii::Point<2>(extremes[0][0] - 1e-9, 0.0),
                              dealii::Point<2>(0.0, extremes[1][1] + 1e-9),
                              dealii::Point<2>(std::nan(""), 0.0)})
    EXPECT_FALSE(locator.locate(outside).has_value());
}
