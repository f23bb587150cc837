// The d = 3 inner rule of the jump-kernel assembly (solver/jump_assembly_3d.cc)
// against the closed-form jump moments of the hard-sphere kernel
// (kernels/kramers_moyal.h, docs/physics.md "Three dimensions"): at a source
// velocity V', with f an FE function the mesh holds exactly,
//   int W(V' -> V) dV                  = r(V'),
//   int W(V' -> V) (V_x - V'_x) dV       = D1_x(V'),
//   int W(V' -> V) (|V|^2 - |V'|^2) dV = 2 V'.D1 + 2 tr D2,
// since the mesh covers the kernel's support ball. W has a 1/q singularity at
// V = V' whose value depends on the direction; the rule must integrate it
// and converge as its point counts grow (InnerRule3D::refined), at source
// points inside a cell and a few per cent of a cell from its faces, edges
// and corners (where the outer rule's Gauss points sit).
#include <solver/effects/boltzmann_gas.h>
#include <solver/jump_assembly.h>
#include <tests/support/scene_builder.h>

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>
#include <deal.II/numerics/vector_tools.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <utility>
#include <vector>

using namespace granbath;

namespace
{
  /// The three moments' relative errors at one source point.
  struct MomentErrors
  {
    double        rate, drift, energy;
    unsigned long evaluations;
  };

  class JumpRule3D : public ::testing::Test
  {
  protected:
    JumpRule3D()
        : f(granbath::testing::make_scene(R"(
set Task = stationary
subsection Physics
  set Dimension = 3
  set Intruder mass = 2
  set Restitution coefficient = 0.8
end
subsection Effects
  set Gas model = boltzmann
end
)")),
          gas(f.scene.gas_state()), effect({f.scene.physics, gas}),
          moments(f.scene.physics, gas), fe(2), dof_handler(mesh)
    {
      // The support ball of every source point below fits inside.
      const double L = 6.0;
      dealii::GridGenerator::subdivided_hyper_cube(mesh, cells, -L, L);
      dof_handler.distribute_dofs(fe);
      x_component.reinit(dof_handler.n_dofs());
      squared.reinit(dof_handler.n_dofs());
      dealii::VectorTools::interpolate(
          dof_handler,
          dealii::ScalarFunctionFromFunctionObject<3>([](const dealii::Point<3> &p)
                                                      { return p[0]; }),
          x_component);
      dealii::VectorTools::interpolate(
          dof_handler,
          dealii::ScalarFunctionFromFunctionObject<3>([](const dealii::Point<3> &p)
                                                      { return p.square(); }),
          squared);
    }

    MomentErrors
    errors(const dealii::Point<3> &source, const InnerRule3D &rule) const
    {
      const auto &kernel = *effect.jump_kernel();
      const auto  a =
          jump_point_integral(dof_handler, fe, kernel, source, x_component, rule);
      const auto b =
          jump_point_integral(dof_handler, fe, kernel, source, squared, rule);
      const granbath::Vec<3> V{{source[0], source[1], source[2]}};
      const auto             m      = moments(V);
      double                 energy = 0;
      for (int i = 0; i < 3; ++i)
        energy += 2 * V[i] * m.D1[i] + 2 * m.D2[i][i];
      return {std::abs(a.rate / m.rate - 1),
              std::abs((a.gain - a.rate * source[0]) - m.D1[0]) / std::abs(m.D1[0]),
              std::abs((b.gain - b.rate * source.square()) - energy) / std::abs(energy),
              a.evaluations};
    }

    static constexpr unsigned int        cells = 12; // 1 physical unit each
    granbath::testing::SceneFixture      f;
    kernels::GasState                    gas;
    effects::BoltzmannGas<3>             effect;
    kernels::KramersMoyalCoefficients<3> moments;
    dealii::Triangulation<3>             mesh;
    dealii::FE_Q<3>                      fe;
    dealii::DoFHandler<3>                dof_handler;
    dealii::Vector<double>               x_component, squared;
  };
} // namespace

TEST_F(JumpRule3D, MomentsConvergeToTheClosedFormsNearFacesEdgesAndCorners)
{
  // Cell [0, 1]^3: inside, 3% from a face, from an edge, from a corner,
  // and a fast intruder (|V| = 2.3, past the gas's thermal speed).
  const std::vector<dealii::Point<3>> sources = {{0.37, 0.61, 0.44},
                                                 {0.03, 0.52, 0.47},
                                                 {0.03, 0.97, 0.41},
                                                 {0.03, 0.97, 0.02},
                                                 {1.6, -1.2, 1.1}};
  for (const auto &p : sources)
  {
    std::vector<MomentErrors> e;
    for (unsigned int level = 0; level <= 3; ++level)
      e.push_back(errors(p, InnerRule3D().refined(level)));
    std::cout << "source " << p << ":";
    for (unsigned int level = 0; level < e.size(); ++level)
      std::cout << "  level " << level << ": r " << e[level].rate << ", D1 "
                << e[level].drift << ", energy " << e[level].energy << " ("
                << e[level].evaluations << " W)";
    std::cout << "\n";
    // The default rule (level 0, what the assembly uses): measured 1e-6 to
    // 4e-5; each level at least 5x better, and level 3 near round-off
    // (measured 2e-14 to 1.4e-9, the largest for the fast intruder).
    for (const auto &[level, bound] :
         std::vector<std::pair<unsigned int, double>>{{0, 1e-4}, {2, 1e-7}, {3, 3e-9}})
      for (const double err : {e[level].rate, e[level].drift, e[level].energy})
        EXPECT_LT(err, bound) << "level " << level;
    for (unsigned int level = 1; level < e.size(); ++level)
      EXPECT_LT(
          std::max({e[level].rate, e[level].drift, e[level].energy}),
          0.2 * std::max({e[level - 1].rate, e[level - 1].drift, e[level - 1].energy}))
          << "level " << level;
  }
}
