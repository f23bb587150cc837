// The automatic domain (meshes::velocity_axes) and the graded axes
// (meshes::cell_widths): every covered distribution lies inside the domain
// to Number of thermal speeds and inside the core to Core thermal speeds;
// the core's cells resolve the narrowest one; a set half width is taken as
// it is; a tail radius widens the domain about the centre; the cell widths
// sum to the axis and grow geometrically outside the core; in 3D the mesh
// is the tensor product of its three axes.
#include <meshes/velocity_mesh.h>

#include <deal.II/grid/tria.h>

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

using namespace granbath;

namespace
{
  MeshSettings
  automatic(const double n_sigmas, const double core_sigmas)
  {
    MeshSettings m;
    m.half_width              = 0;
    m.n_sigmas                = n_sigmas;
    m.cells_per_thermal_speed = 2;
    m.grading                 = 1.2;
    m.core_half_width         = 0;
    m.core_sigmas             = core_sigmas;
    return m;
  }
} // namespace

TEST(VelocityAxes, AutomaticDomainCoversEveryDistribution)
{
  // The stationary state and a start offset by (6, -3) at twice its width.
  const std::vector<std::array<double, 3>> covered = {{{0, 0, 1}}, {{6, -3, 2}}};
  const auto                               axes =
      meshes::velocity_axes<2>(automatic(8, 5), {{0, 0}}, covered, {}, true);
  // Per axis the union of mean -/+ 8 thermal speeds of both.
  EXPECT_EQ(axes[0].lower, 6 - 8 * 2);
  EXPECT_EQ(axes[0].upper, 6 + 8 * 2);
  EXPECT_EQ(axes[1].lower, -3 - 8 * 2);
  EXPECT_EQ(axes[1].upper, -3 + 8 * 2);
  EXPECT_EQ(axes[0].core_lower, -5);
  EXPECT_EQ(axes[0].core_upper, 6 + 5 * 2);
  EXPECT_EQ(axes[0].cell_width, 0.5); // the narrowest, width 1, at 2 cells
  // A stage mesh resolves only what it covers: here width 2.
  const auto stage =
      meshes::velocity_axes<2>(automatic(8, 5), {{0, 0}}, {{{{6, -3, 2}}}}, {}, false);
  EXPECT_EQ(stage[1].cell_width, 1.0);
  // Heavy tails widen the domain about the centre, not the core.
  const auto tails =
      meshes::velocity_axes<2>(automatic(8, 5), {{0, 0}}, covered, 100.0, true);
  EXPECT_EQ(tails[0].lower, -100);
  EXPECT_EQ(tails[1].upper, 100);
  EXPECT_EQ(tails[0].core_upper, axes[0].core_upper);
}

TEST(VelocityAxes, SetHalfWidthAndCore)
{
  MeshSettings m    = automatic(8, 5);
  m.half_width      = 4;
  m.core_half_width = 2;
  const auto axes =
      meshes::velocity_axes<2>(m, {{1, -1}}, {{{{1, -1, 1}}}}, 50.0, true);
  EXPECT_EQ(axes[0].lower, -3);
  EXPECT_EQ(axes[0].upper, 5);
  EXPECT_EQ(axes[1].core_lower, -3);
  EXPECT_EQ(axes[1].core_upper, 1);
}

TEST(VelocityAxes, CellWidthsSumToTheAxisAndGrowGeometrically)
{
  const meshes::AxisLayout axis{-20, 30, -3, 4, 0.5, 1.3};
  const auto               w = meshes::cell_widths(axis);
  EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 50.0, 1e-12);
  std::vector<double> centre(w.size());
  double              x = axis.lower;
  for (std::size_t i = 0; i < w.size(); ++i)
  {
    centre[i] = x + w[i] / 2;
    x += w[i];
  }
  unsigned int n_graded = 0;
  for (std::size_t i = 0; i < w.size(); ++i)
  {
    if (centre[i] > axis.core_lower && centre[i] < axis.core_upper)
    {
      EXPECT_NEAR(w[i], 0.5, 1e-12);
    }
    // Outside the core each cell is the grading ratio wider than its
    // neighbour towards the core.
    if (i > 0 && centre[i - 1] > axis.core_upper)
    {
      EXPECT_NEAR(w[i] / w[i - 1], 1.3, 1e-12);
      ++n_graded;
    }
    if (i + 1 < w.size() && centre[i + 1] < axis.core_lower)
    {
      EXPECT_NEAR(w[i] / w[i + 1], 1.3, 1e-12);
      ++n_graded;
    }
  }
  EXPECT_GT(n_graded, 10u);
}

// The same rules in velocity space (d = 3): a start offset along every axis
// is covered per axis, and the mesh is the tensor product of the three
// axes' cells, filling the box exactly.
TEST(VelocityAxes, ThreeDimensionalMeshIsTheTensorProductOfItsAxes)
{
  const std::vector<std::array<double, 4>> covered = {{{0, 0, 0, 1}}, {{6, -3, 2, 2}}};
  const auto                               axes =
      meshes::velocity_axes<3>(automatic(8, 5), {{0, 0, 0}}, covered, {}, true);
  EXPECT_EQ(axes[0].lower, 6 - 8 * 2);
  EXPECT_EQ(axes[1].upper, -3 + 8 * 2);
  EXPECT_EQ(axes[2].lower, 2 - 8 * 2);
  EXPECT_EQ(axes[2].upper, 2 + 8 * 2);
  EXPECT_EQ(axes[2].core_lower, 2 - 5 * 2);
  EXPECT_EQ(axes[2].cell_width, 0.5);
  dealii::Triangulation<3> tria;
  meshes::make_velocity_mesh<3>(tria, axes);
  std::size_t cells  = 1;
  double      volume = 1;
  for (const auto &a : axes)
  {
    cells *= meshes::cell_widths(a).size();
    volume *= a.upper - a.lower;
  }
  EXPECT_EQ(tria.n_active_cells(), cells);
  double measure = 0;
  for (const auto &cell : tria.active_cell_iterators())
    measure += cell->measure();
  EXPECT_NEAR(measure, volume, 1e-9 * volume);
}
