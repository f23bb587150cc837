#pragma once
// Memory an FE problem will need, estimated from the mesh layout before
// anything is allocated (docs/stability.md, "Resource guards"): a scene that
// would exceed the budget stops at once with the estimate and what to change,
// instead of running for minutes or swapping.
//
// The model, for n dofs of Q_p on n_cells quadrilaterals (d = 2):
//  - the local pattern (fluxes, loss, mass): n (2p+1)^d entries at most;
//  - a jump kernel adds the cells within its reach: about n^2 times the
//    coupled fraction f (the mean share of the domain within reach);
//  - per entry of the operator's pattern: the pattern's column index (4
//    bytes) and its build (the dynamic pattern, ~6 bytes), the mass matrix
//    and the operator (8 bytes each), and the stage/shifted copy a solver
//    makes (8 bytes): 34 bytes;
//  - the sparse LU (UMFPACK) of the local pattern: fill ~ c n log2(n) (2p+1)
//    entries in 2D, c' n^(4/3) in 3D, at 12 bytes each, for as many
//    factorisations as the solve holds at once (an evolve: the mass matrix
//    and the stage matrices the integrator keeps; a stationary solve: its
//    LU and the mass matrix's Cholesky); c calibrated against measured peak
//    RSS, c' against UMFPACK's fill (docs/stability.md);
//  - a jump kernel's pattern that fills most of n^2 is solved by a dense LU
//    (DenseSolver, solver/discrete_operator.h): 8 n^2 bytes more;
//  - a few dozen vectors of n doubles (Krylov bases, ARKODE's stages);
//  - an iterative stationary solve (GMRES with BoomerAMG, local operators
//    only) holds no LU: instead PETSc's copy of the pinned operator, hypre's
//    copy of it and the AMG hierarchy, per entry of the neighbour pattern
//    as it is (the tensor product of the axes' patterns; a constant
//    measured, docs/stability.md), and GMRES's Krylov basis.

#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace granbath
{
  /// Subsection Resources; declares and parses itself.
  struct ResourceSettings
  {
    /// Bytes the problem may need, 0: unchecked; Resources/Memory budget,
    /// or where that is 0, 80% of the machine's available memory.
    double memory_budget = 0;
    /// Where memory_budget came from, for the message of a run it stops.
    std::string memory_budget_origin;

    static void
    declare_parameters(dealii::ParameterHandler &prm);
    void
    parse_parameters(dealii::ParameterHandler &prm);
  };

  /// Stage factorisations (M - gamma K for distinct gammas) the time
  /// integrator keeps at once (solver/time_integrator.cc).
  constexpr unsigned int kept_stage_factorizations = 3;

  /// Sparse factorisations a solve holds at once: an evolve the mass
  /// matrix's and the kept stage matrices'; a stationary solve its own LU
  /// and the mass matrix's.
  constexpr unsigned int evolve_factorizations     = 1 + kept_stage_factorizations;
  constexpr unsigned int stationary_factorizations = 2;

  struct MemoryEstimate
  {
    double n_cells              = 0;
    double n_dofs               = 0;
    double local_entries        = 0; ///< of the neighbour pattern
    double operator_entries     = 0; ///< of the operator's pattern (jump kernel: wide)
    double factor_entries       = 0; ///< of one sparse LU of the local pattern
    double dense_entries        = 0; ///< of the dense LU (DenseSolver), or 0
    unsigned int factorizations = evolve_factorizations; ///< held at once
    /// The iterative stationary solve's estimate: no LU (factor_entries and
    /// factorizations unused), the AMG preconditioner's bytes instead.
    bool   iterative            = false;
    double preconditioner_bytes = 0;
    double bytes                = 0; ///< total estimate

    /// "n_dofs dofs, E matrix entries (x GB), LU ~F entries (y GB): z GB".
    std::string
    description() const;
  };

  /// The estimate for a tensor-product mesh of \p cells_per_axis[i] cells
  /// along axis i, of degree \p degree, with a jump kernel coupling the
  /// fraction \p coupled_fraction of the dofs to each dof (0 for a local
  /// operator), holding \p factorizations sparse LUs at once, or with
  /// \p iterative the GMRES-AMG stationary solve instead of any LU. The LU
  /// fill is the one measured in 2D and in 3D (docs/stability.md); any other
  /// dimension is a logic error.
  MemoryEstimate
  estimate_fe_memory(const std::vector<double> &cells_per_axis,
                     unsigned int               degree,
                     double                     coupled_fraction,
                     unsigned int               factorizations = evolve_factorizations,
                     bool                       iterative      = false);

  /// Bytes as "1.23 GB" / "456 MB".
  std::string
  format_bytes(double bytes);
} // namespace granbath
