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

  void
  FokkerPlanckProblem::check_memory(const std::array<meshes::AxisLayout, 2> &axes)
  {
    // A jump kernel couples each cell to those within its reach: the mean
    // share of the domain within reach (plus a cell), sampled on a grid.
    double coupled = 0;
    if (combined.has_jump_kernel)
    {
      const double           width  = axes[0].upper - axes[0].lower;
      const double           height = axes[1].upper - axes[1].lower;
      const double           cell = std::hypot(axes[0].cell_width, axes[1].cell_width);
      constexpr unsigned int n_samples = 8;
      for (const auto &e : effects)
        if (const auto *kernel = e->jump_kernel(); kernel != nullptr)
          for (unsigned int i = 0; i < n_samples; ++i)
            for (unsigned int j = 0; j < n_samples; ++j)
            {
              const Vec2 V{
                  {(axes[0].lower + (i + 0.5) / n_samples * width) * scaled.velocity,
                   (axes[1].lower + (j + 0.5) / n_samples * height) * scaled.velocity}};
              const double R = kernel->reach(V) / scaled.velocity + cell;
              coupled += std::min(1.0, M_PI * R * R / (width * height)) /
                         (n_samples * n_samples);
            }
      coupled = std::min(1.0, coupled);
    }
    const auto at_degree = [&](const unsigned int degree)
    {
      return estimate_fe_memory(
          static_cast<double>(meshes::cell_widths(axes[0]).size()),
          static_cast<double>(meshes::cell_widths(axes[1]).size()),
          degree,
          coupled);
    };
    memory = at_degree(scene.degree);
    // The error estimate's second solve (one degree higher on this mesh) is
    // checked now too, before the run spends its time.
    const MemoryEstimate second = scene.estimate_degree > scene.degree
                                      ? at_degree(scene.estimate_degree)
                                      : memory;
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

  void
  FokkerPlanckProblem::setup_mesh()
  {
    const auto &m = scene.mesh;
    // Heavy-tailed effects size the automatic domain from their zero-flux
    // profile too.
    const std::optional<double> tail =
        m.half_width == 0 && combined.tail_tolerance > 0
            ? std::optional<double>(tail_radius(combined.tail_tolerance))
            : std::nullopt;
    const auto axes = meshes::velocity_axes<2>(
        m, reference_mean, covered_distributions(), tail, !design);
    check_memory(axes);
    meshes::make_velocity_mesh<2>(triangulation, axes);
    dof_handler.distribute_dofs(fe);
    for (unsigned int d = 0; d < 2; ++d)
      box[d] = {{axes[d].lower, axes[d].upper}};

    choose_weight();
    // The start's density is the caller's (a previous stage's evaluator):
    // not kept beyond the construction.
    if (design)
      design->start_density = nullptr;

    if (!unknown_only)
      setup_sparsity();
  }

  void
  FokkerPlanckProblem::setup_sparsity()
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
} // namespace granbath
