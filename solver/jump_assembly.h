#pragma once
// Assembly of a general jump kernel W(V -> V + D) (solver/effect.h, JumpKernel)
// into the sparse part of the discrete operator, gain and loss together, in
// the weak form of the master equation
//   int phi_i L[P] dV = int dV' P(V') int dD W(V' -> V' + D) (phi_i(V' + D) -
//   phi_i(V')),
// P = sum_j h_j w phi_j (test functions phi_i, trial functions w phi_j):
//   K_ij += sum_{q' in source cells} JxW' w(V'_q') phi_j(V'_q') g_i(V'_q'),
//   g_i(V') = int_{domain} W(V' -> V) phi_i(V) dV - r_in(V') phi_i(V'),
//   r_in(V') = int_{domain} W(V' -> V) dV.
// Mass is conserved by construction: sum_i g_i = r_in - r_in = 0, because the
// phi_i are a partition of unity on the domain; jumps that would leave the
// domain are dropped from gain and loss alike (the kernel truncated to the
// domain).
//
// The inner integral over V is done cell by cell, in polar coordinates around
// the source point V' (jump length q, angle theta), over the part of the
// target cell within the kernel's reach: the angular range is split at the
// cell's corners, so that the ray's entry and exit distances are smooth in
// theta on each piece (Gauss-Legendre in theta), and the ray's stretch inside
// the cell is split into panels no longer than the kernel's width (Gauss-
// Legendre in q, d^2D = q dq dtheta). Inside a cell phi_i is a polynomial and
// W is analytic away from D = 0, which the polar coordinates put at q = 0
// with its direction dependence resolved: every piece is smooth, and the
// rule converges exponentially in its point counts. The outer integral over
// V' is a Gauss rule of degree + 2 points per direction in each source cell.
//
// The mesh must be a tensor-product grid of axis-aligned rectangles (as
// meshes/velocity_mesh.h makes). d = 2.

#include <solver/effect.h>

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/sparse_matrix.h>

#include <functional>

namespace granbath
{
  struct JumpAssemblyStatistics
  {
    double        seconds            = 0;
    unsigned long kernel_evaluations = 0;
  };

  // Declared for any d, defined for d = 2 (the polar rule above); d = 3
  // adds its own specialisations (spherical rays around the source point).

  /// Add to \p dsp the couplings of every source cell's dofs with the dofs of
  /// every cell within the kernel's reach of it (\p velocity_unit: physical
  /// velocity per scaled unit).
  template <int dim>
  void
  add_jump_sparsity(const dealii::DoFHandler<dim>  &dof_handler,
                    const JumpKernel<dim>          &kernel,
                    double                          velocity_unit,
                    dealii::DynamicSparsityPattern &dsp);

  /// K += the kernel's gain and loss (scaled units: \p velocity_unit and
  /// \p time_unit convert; \p weight is w at a scaled velocity). With
  /// \p progress, a line on stderr every second on a terminal, every 5 s
  /// otherwise (source cells done, time elapsed and left).
  template <int dim>
  JumpAssemblyStatistics
  assemble_jump_kernel(const dealii::DoFHandler<dim> &dof_handler,
                       const dealii::FE_Q<dim>       &fe,
                       const JumpKernel<dim>         &kernel,
                       double                         velocity_unit,
                       double                         time_unit,
                       const std::function<double(const dealii::Point<dim> &)> &weight,
                       dealii::SparseMatrix<double>                            &K,
                       bool progress = false);

  template <>
  void
  add_jump_sparsity<2>(const dealii::DoFHandler<2> &,
                       const JumpKernel<2> &,
                       double,
                       dealii::DynamicSparsityPattern &);

  template <>
  JumpAssemblyStatistics
  assemble_jump_kernel<2>(const dealii::DoFHandler<2> &,
                          const dealii::FE_Q<2> &,
                          const JumpKernel<2> &,
                          double,
                          double,
                          const std::function<double(const dealii::Point<2> &)> &,
                          dealii::SparseMatrix<double> &,
                          bool);

  // d = 3: the spherical rule is not written yet, and no effect has a 3D
  // jump kernel (the registry's create_3d of boltzmann is empty, and a 3D
  // scene choosing it stops at validation); these throw std::logic_error.
  template <>
  void
  add_jump_sparsity<3>(const dealii::DoFHandler<3> &,
                       const JumpKernel<3> &,
                       double,
                       dealii::DynamicSparsityPattern &);

  template <>
  JumpAssemblyStatistics
  assemble_jump_kernel<3>(const dealii::DoFHandler<3> &,
                          const dealii::FE_Q<3> &,
                          const JumpKernel<3> &,
                          double,
                          double,
                          const std::function<double(const dealii::Point<3> &)> &,
                          dealii::SparseMatrix<double> &,
                          bool);
} // namespace granbath
