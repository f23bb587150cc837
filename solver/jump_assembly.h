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
// In d = 3 the inner integral is done by boxes graded towards the source
// point, with pyramids around it (solver/jump_assembly_3d.cc, InnerRule3D).
//
// The mesh must be a tensor-product grid of axis-aligned boxes (as
// meshes/velocity_mesh.h makes).

#include <solver/effect.h>

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>

#include <functional>

namespace granbath
{
  struct JumpAssemblyStatistics
  {
    double        seconds            = 0;
    unsigned long kernel_evaluations = 0;
  };

  /// The d = 3 inner rule's constants; the defaults are what the assembly
  /// uses (their convergence: docs/effect_boltzmann.md, "Three dimensions").
  struct InnerRule3D
  {
    /// A box away from the source point is taken by a Gauss rule once its
    /// distance is eta times its longest side, else halved.
    double eta = 1.0;
    /// Gauss points per axis of such a box, at least.
    unsigned int box_points = 4;
    /// Gauss points per axis of a pyramid's face, at least.
    unsigned int face_points = 4;
    /// Gauss points per panel along a pyramid's rays (panels no longer than
    /// the kernel's width).
    unsigned int radial_points = 6;
    /// Gauss points per kernel width k sigma along a box's side or face.
    double points_per_width = 2.0;

    /// Every count raised by 2 level, eta and the density by (1 + level/2).
    InnerRule3D
    refined(unsigned int level) const;
  };

  /// The inner integral at one source point (a check of the rule).
  struct JumpPointIntegral
  {
    double        gain        = 0; ///< int W(V' -> V) f(V) dV, f the FE function
    double        rate        = 0; ///< int W(V' -> V) dV over the domain (r_in)
    unsigned long evaluations = 0; ///< of W
  };

  /// For the FE function with \p coefficients on \p dof_handler, whose mesh
  /// is in physical velocities: the d = 3 rule's gain and rate at the
  /// physical velocity \p source.
  JumpPointIntegral
  jump_point_integral(const dealii::DoFHandler<3>  &dof_handler,
                      const dealii::FE_Q<3>        &fe,
                      const JumpKernel<3>          &kernel,
                      const dealii::Point<3>       &source,
                      const dealii::Vector<double> &coefficients,
                      const InnerRule3D            &rule);

  // add_jump_sparsity is instantiated for d = 2 and 3; assemble_jump_kernel
  // is specialised for d = 2 (jump_assembly.cc, the polar rule above) and
  // d = 3 (jump_assembly_3d.cc).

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
  JumpAssemblyStatistics
  assemble_jump_kernel<2>(const dealii::DoFHandler<2> &,
                          const dealii::FE_Q<2> &,
                          const JumpKernel<2> &,
                          double,
                          double,
                          const std::function<double(const dealii::Point<2> &)> &,
                          dealii::SparseMatrix<double> &,
                          bool);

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
