// FokkerPlanckProblem: the mass solve and the stationary solves.
#include <solver/fokker_planck.h>
#include <solver/fokker_planck_parts.h>

#include <solver/iterative_solver.h>
#include <solver/sparse_cholesky.h>

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q1.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/sparse_direct.h>

#include <cmath>
#include <functional>
#include <vector>

namespace granbath
{
  using namespace dealii;

  namespace
  {
    /// The iterative stationary solve's GMRES stops at this residual
    /// relative to the right-hand side's: T_tr then matches the direct
    /// solve's to 2.4e-14 relative at Q4 on the 3D Langevin scene, where
    /// 1e-12 left 9.8e-12, a margin of only 10 over the 1e-10 asked for
    /// (docs/benchmarks.md, "Three dimensions: the FE solve";
    /// unit/IterativeStationarySolve).
    constexpr double stationary_relative_tolerance = 1e-14;

    /// The degree of freedom whose support point is nearest \p centre.
    template <int dim>
    unsigned int
    nearest_dof(const DoFHandler<dim> &dof_handler, const Point<dim> &centre)
    {
      std::vector<Point<dim>> points(dof_handler.n_dofs());
      DoFTools::map_dofs_to_support_points(MappingQ1<dim>(), dof_handler, points);
      unsigned int nearest = 0;
      for (unsigned int i = 1; i < points.size(); ++i)
        if (points[i].distance_square(centre) < points[nearest].distance_square(centre))
          nearest = i;
      return nearest;
    }
  } // namespace

  template <int dim>
  Vector<double>
  FokkerPlanckProblem<dim>::solve_mass(const Vector<double> &rhs) const
  {
    // The mass matrix is local: with a jump kernel's wide pattern, factorise
    // its entries on the neighbour pattern only (the others are zero).
    SparseMatrix<double> near_mass;
    if (op.near_field() != nullptr)
      restrict_to_pattern(mass, *op.near_field(), near_mass);
    // Symmetric positive definite: CHOLMOD's Cholesky (solver/sparse_cholesky.h).
    SparseCholesky solver;
    solver.initialize(op.near_field() != nullptr ? near_mass : mass);
    Vector<double> h(dof_handler.n_dofs());
    solver.vmult(h, rhs);
    return h;
  }

  template <int dim>
  Vector<double>
  FokkerPlanckProblem<dim>::constrained_solve(const Vector<double> &rhs,
                                              const double          target_mass) const
  {
    // K h = rhs with c^T h = mass. The zero-flux K has zero column sums (1^T K =
    // 0), so any one row is redundant, and the null space is the stationary
    // state. Replace the row of the degree of freedom nearest the stationary
    // mean (where P is largest) by h_r = 1 (homogeneous solution h0) or h_r = 0
    // (particular solution hp, only with a source), solve both with one LU, and
    // fix the mass with h = hp + t h0.
    // Why not the bordered system [K c; c^T 0] [h; lambda] = [rhs; mass]: its
    // multiplier, zero for a compatible right-hand side, comes out at round-off
    // and acts as a source c_i lambda in every row. Where c_i (the cell area)
    // is large and P tiny, the far field of a power-law tail (P ~ 1e-25 of its
    // peak at 1e3 thermal speeds), that source swamps the solution: at M = 2,
    // alpha = 1 it scattered a2 by 3e-4 between meshes.
    // The iterative solve (stationary_solve_is_iterative(), local operators
    // only) takes the same pinned system from GMRES, preconditioned by
    // BoomerAMG for a ratio unknown and ILU(0) for the density
    // (solver/iterative_solver.h says why).
    const unsigned int n = dof_handler.n_dofs();
    Point<dim>         centre;
    for (unsigned int d = 0; d < dim; ++d)
      centre[d] = reference_mean[d];
    const unsigned int pinned = nearest_dof(dof_handler, centre);

    SparseMatrix<double> matrix;
    OperatorSolver       direct;
    IterativeSolver      iterative;
    last_stationary_iterations = 0;
    std::function<void(Vector<double> &, const Vector<double> &)> solve;
    if (iterative_stationary)
    {
      iterative.initialize(op.sparse(),
                           pinned,
                           stationary_relative_tolerance,
                           unknown_kind() == Unknown::density
                               ? IterativeSolver::Preconditioner::ilu
                               : IterativeSolver::Preconditioner::amg);
      solve = [&](Vector<double> &x, const Vector<double> &b)
      {
        iterative.vmult(x, b);
        last_stationary_iterations += iterative.last_iterations();
      };
    }
    else
    {
      matrix.reinit(sparsity);
      matrix.copy_from(op.sparse());
      for (auto it = matrix.begin(pinned); it != matrix.end(pinned); ++it)
        it->value() = (it->column() == pinned) ? 1.0 : 0.0;
      // A jump kernel's wide pattern: GMRES on the whole matrix,
      // preconditioned by the factorised near field (at M = 2 the pattern is
      // dense).
      direct.initialize(matrix, op.low_rank().without_row(pinned), op.near_field());
      solve = [&](Vector<double> &x, const Vector<double> &b) { direct.vmult(x, b); };
    }

    Vector<double> unit(n), h(n);
    unit(pinned) = 1.0;
    solve(h, unit);
    const double c_h0 = mass_functional * h;
    if (rhs.l2_norm() == 0)
    {
      h *= target_mass / c_h0;
      return h;
    }
    Vector<double> source = rhs, hp(n);
    source(pinned)        = 0.0;
    solve(hp, source);
    hp.add((target_mass - mass_functional * hp) / c_h0, h);
    return hp;
  }

  template <int dim>
  Vector<double>
  FokkerPlanckProblem<dim>::stationary_solution() const
  {
    return constrained_solve(Vector<double>(dof_handler.n_dofs()), 1.0);
  }

  template <int dim>
  Vector<double>
  FokkerPlanckProblem<dim>::stationary_solution(
      const std::function<double(const Point<dim> &)> &source,
      const double                                     target_mass) const
  {
    // 0 = K h + b with b_i = int phi_i s (the test functions are phi_i, the
    // trial functions w phi_j).
    const QGauss<dim> quadrature(fe.degree + 3);
    FEValues<dim>     fe_values(
        fe, quadrature, update_values | update_quadrature_points | update_JxW_values);
    Vector<double> b(dof_handler.n_dofs()), cell_b(fe.n_dofs_per_cell());
    std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
    for (const auto &cell : dof_handler.active_cell_iterators())
    {
      fe_values.reinit(cell);
      cell_b = 0;
      for (unsigned int q = 0; q < quadrature.size(); ++q)
      {
        const double value = source(fe_values.quadrature_point(q)) * fe_values.JxW(q);
        for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
          cell_b(i) += fe_values.shape_value(i, q) * value;
      }
      cell->get_dof_indices(dofs);
      for (unsigned int i = 0; i < fe.n_dofs_per_cell(); ++i)
        b(dofs[i]) -= cell_b(i);
    }
    return constrained_solve(b, target_mass);
  }

  // The members this file defines, for d = 2.
  template Vector<double>
  FokkerPlanckProblem<2>::solve_mass(const Vector<double> &rhs) const;
  template Vector<double>
  FokkerPlanckProblem<2>::constrained_solve(const Vector<double> &rhs,
                                            const double          target_mass) const;
  template Vector<double>
  FokkerPlanckProblem<2>::stationary_solution() const;
  template Vector<double>
  FokkerPlanckProblem<2>::stationary_solution(
      const std::function<double(const Point<2> &)> &source,
      const double                                   target_mass) const;
  template Vector<double>
  FokkerPlanckProblem<3>::solve_mass(const Vector<double> &rhs) const;
  template Vector<double>
  FokkerPlanckProblem<3>::constrained_solve(const Vector<double> &rhs,
                                            const double          target_mass) const;
  template Vector<double>
  FokkerPlanckProblem<3>::stationary_solution() const;
  template Vector<double>
  FokkerPlanckProblem<3>::stationary_solution(
      const std::function<double(const Point<3> &)> &source,
      const double                                   target_mass) const;
} // namespace granbath
