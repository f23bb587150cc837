// FokkerPlanckProblem: the memory guard, the velocity mesh and the sparsity patterns.
#include <solver/fokker_planck.h>
#include <solver/fokker_planck_parts.h>

#include <kernels/text.h>
#include <meshes/velocity_mesh.h>
#include <solver/jump_assembly.h>

#include <deal.II/dofs/dof_tools.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// Volume of the d-ball of radius \p R.
    template <int dim>
    double
    ball_volume(const double R)
    {
      if constexpr (dim == 2)
        return M_PI * R * R;
      else
        return 4.0 / 3.0 * M_PI * R * R * R;
    }
  } // namespace

  template <int dim>
  void
  FokkerPlanckProblem<dim>::check_memory(
      const std::array<meshes::AxisLayout, dim> &axes)
  {
    // A jump kernel couples each cell to those within its reach: the mean
    // share of the domain within reach (plus a cell), sampled on a grid.
    double coupled = 0;
    if (combined.has_jump_kernel)
    {
      std::array<double, dim> extent, cell_width;
      double                  volume = 1;
      for (unsigned int d = 0; d < dim; ++d)
      {
        extent[d]     = axes[d].upper - axes[d].lower;
        cell_width[d] = axes[d].cell_width;
        volume *= extent[d];
      }
      const double           cell      = euclidean_norm<dim>(cell_width);
      constexpr unsigned int n_samples = 8;
      const unsigned int     n_points  = Utilities::fixed_power<dim>(n_samples);
      for (const auto &e : effects)
        if (const auto *kernel = e->jump_kernel(); kernel != nullptr)
          for (unsigned int k = 0; k < n_points; ++k)
          {
            // Sample k of the grid, the last axis fastest.
            Vec<dim>     V;
            unsigned int rest = k;
            for (int d = dim - 1; d >= 0; --d)
            {
              const unsigned int i = rest % n_samples;
              rest /= n_samples;
              V[d] =
                  (axes[d].lower + (i + 0.5) / n_samples * extent[d]) * scaled.velocity;
            }
            const double R = kernel->reach(V) / scaled.velocity + cell;
            coupled += std::min(1.0, ball_volume<dim>(R) / volume) / n_points;
          }
      coupled = std::min(1.0, coupled);
    }
    const auto at_degree = [&](const unsigned int degree, const bool iterative)
    {
      std::vector<double> cells_per_axis;
      for (const auto &axis : axes)
        cells_per_axis.push_back(static_cast<double>(meshes::cell_widths(axis).size()));
      return estimate_fe_memory(
          cells_per_axis, degree, coupled, scene.held_factorizations, iterative);
    };
    // The stationary solver (Discretization/Stationary solver). GMRES needs a
    // sparse operator on the neighbour pattern, and saves memory only where
    // no time integrator factorises its stages anyway. 'auto' takes it for a
    // stationary task in 3D, where it is 1.5-5.4 times faster than the LU at
    // Q2-Q4 and needs 0.3-0.43 of its peak memory (docs/benchmarks.md, "Three
    // dimensions: the FE solve"), and wherever the LU would not fit; in 2D
    // the LU (fill n log n) is the faster.
    using Choice        = DiscretizationSettings::StationarySolver;
    const Choice choice = scene.stationary_solver;
    const bool   local  = !combined.has_jump_kernel && !combined.has_gain;
    const bool   iterate =
        local && scene.held_factorizations == stationary_factorizations;
    AssertThrow(
        local || choice != Choice::iterative,
        dealii::ExcMessage(
            "Discretization/Stationary solver = iterative solves local operators "
            "only (bath, langevin, kramers-moyal), not a jump kernel's or a gain "
            "term's: set it to auto or direct"));
    const auto solve_at = [&](const unsigned int degree)
    {
      const MemoryEstimate direct = at_degree(degree, false);
      const bool           direct_fits =
          scene.memory_budget <= 0 || direct.bytes <= scene.memory_budget;
      if (!iterate || choice == Choice::direct ||
          (choice == Choice::automatic && dim == 2 && direct_fits))
        return direct;
      return at_degree(degree, true);
    };
    memory               = solve_at(scene.degree);
    iterative_stationary = choice == Choice::iterative || memory.iterative;
    // The error estimate's second solve (one degree higher on this mesh) is
    // checked now too, before the run spends its time; its own problem
    // chooses its solver the same way.
    const MemoryEstimate second =
        scene.estimate_degree > scene.degree ? solve_at(scene.estimate_degree) : memory;
    // The run's own need first; the estimate's only when the run fits.
    const bool second_larger = scene.memory_budget > 0 &&
                               memory.bytes <= scene.memory_budget &&
                               second.bytes > memory.bytes;
    const auto       &checked = second_larger ? second : memory;
    const std::string what =
        (design ? design->label : std::string("the FE problem")) +
        (second_larger ? " at Discretization/Element degree = " +
                             std::to_string(scene.estimate_degree) +
                             " (the error estimate's second solve, Accuracy/Error "
                             "estimate)"
                       : std::string());
    AssertThrow(scene.memory_budget <= 0 || checked.bytes <= scene.memory_budget,
                dealii::ExcMessage(
                    what + " would need about " + checked.description() +
                    ", more than the memory budget of " +
                    format_bytes(scene.memory_budget) + " (" +
                    scene.memory_budget_origin +
                    "); lower Mesh/Cells per thermal speed, Discretization/Element "
                    "degree or Mesh/Number of thermal speeds, or raise "
                    "Resources/Memory budget if the machine has the memory"));
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::setup_mesh()
  {
    const auto &m = scene.mesh;
    // Heavy-tailed effects size the automatic domain from their zero-flux
    // profile too.
    const std::optional<double> tail =
        m.half_width == 0 && combined.tail_tolerance > 0
            ? std::optional<double>(tail_radius(combined.tail_tolerance))
            : std::nullopt;
    const auto axes = meshes::velocity_axes<dim>(
        m, reference_mean, covered_distributions(), tail, !design);
    check_memory(axes);
    meshes::make_velocity_mesh<dim>(triangulation, axes);
    dof_handler.distribute_dofs(fe);
    for (unsigned int d = 0; d < dim; ++d)
      box[d] = {{axes[d].lower, axes[d].upper}};

    choose_weight();
    // The start's density is the caller's (a previous stage's evaluator):
    // not kept beyond the construction.
    if (design)
      design->start_density = nullptr;

    if (!unknown_only)
      setup_sparsity();
  }

  template <int dim>
  void
  FokkerPlanckProblem<dim>::setup_sparsity()
  {
    DynamicSparsityPattern dsp(dof_handler.n_dofs());
    DoFTools::make_sparsity_pattern(dof_handler, dsp);
    // A jump kernel couples every cell with those within its reach; the mass
    // matrix shares the pattern, so that M - gamma K needs no second one. The
    // neighbour pattern is kept as the operator's near field, which is what
    // the solvers factorise (NearFieldSolver, solver/discrete_operator.h).
    if (combined.has_jump_kernel)
      near_sparsity.copy_from(dsp);
    for (const auto &e : effects)
      if (e->jump_kernel() != nullptr)
        add_jump_sparsity(dof_handler, *e->jump_kernel(), scaled.velocity, dsp);
    sparsity.copy_from(dsp);
    mass.reinit(sparsity);
    op.reinit(sparsity);
    op.set_near_field(combined.has_jump_kernel ? &near_sparsity : nullptr);
    for (const auto &e : effects)
      for (unsigned int k = 0; k < e->gain_terms().size(); ++k)
      {
        op.low_rank().U.emplace_back(dof_handler.n_dofs());
        op.low_rank().V.emplace_back(dof_handler.n_dofs());
      }
    mass_functional.reinit(dof_handler.n_dofs());
  }

  // The members this file defines, for d = 2.
  template void
  FokkerPlanckProblem<2>::check_memory(const std::array<meshes::AxisLayout, 2> &axes);
  template void
  FokkerPlanckProblem<2>::setup_mesh();
  template void
  FokkerPlanckProblem<2>::setup_sparsity();
  template void
  FokkerPlanckProblem<3>::check_memory(const std::array<meshes::AxisLayout, 3> &axes);
  template void
  FokkerPlanckProblem<3>::setup_mesh();
  template void
  FokkerPlanckProblem<3>::setup_sparsity();
} // namespace granbath
