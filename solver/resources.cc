#include "resources.h"

#include <solver/discrete_operator.h>

#include <deal.II/base/parameter_handler.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace granbath
{
  namespace
  {
    /// Fill of a sparse LU of a 2D FE matrix per n log2(n) (2p+1), and of a
    /// 3D one per n^(4/3) (nested dissection's separators): measured,
    /// docs/stability.md ("Resource guards").
    constexpr double lu_fill_constant        = 1.0;
    constexpr double lu_fill_constant_3d     = 40;
    constexpr double bytes_per_pattern_entry = 34;
    constexpr double bytes_per_lu_entry      = 12;
    constexpr double vectors                 = 40;
    /// The iterative stationary solve per entry of the neighbour pattern as
    /// it is (not the (2p+1)^d bound): PETSc's copy of the operator (12
    /// bytes), hypre's (12) and the AMG hierarchy, 32-37 measured on the
    /// 3D Langevin operator at Q3 and Q4 (docs/stability.md, "Resource
    /// guards").
    /// Its Krylov basis: GMRES's restart length of vectors
    /// (solver/iterative_solver.cc).
    constexpr double bytes_per_amg_entry = 40;
    constexpr double krylov_vectors      = 100;

    /// MemAvailable of /proc/meminfo in bytes, 0 if unknown.
    double
    available_memory_bytes()
    {
      std::ifstream meminfo("/proc/meminfo");
      std::string   key, unit;
      double        kb = 0;
      while (meminfo >> key >> kb >> unit)
        if (key == "MemAvailable:")
          return kb * 1024;
      return 0;
    }
  } // namespace

  void
  ResourceSettings::declare_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Resources");
    prm.declare_entry(
        "Memory budget",
        "0",
        dealii::Patterns::Double(0),
        "Memory in GB a run may need (FE matrices and factorisations, the Monte "
        "Carlo's buffers), estimated before anything is allocated; a scene above it "
        "stops at once with the estimate. 0 = 80% of the machine's available memory "
        "(MemAvailable in /proc/meminfo) (docs/stability.md).");
    prm.leave_subsection();
  }

  void
  ResourceSettings::parse_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Resources");
    const double budget_gb = prm.get_double("Memory budget");
    prm.leave_subsection();
    memory_budget        = 0;
    memory_budget_origin = "";
    if (budget_gb > 0)
    {
      memory_budget        = budget_gb * 1e9;
      memory_budget_origin = "Resources/Memory budget";
    }
    else if (const double available = available_memory_bytes(); available > 0)
    {
      memory_budget        = 0.8 * available;
      memory_budget_origin = "80% of the " + format_bytes(available) +
                             " available, Resources/Memory budget = 0";
    }
  }

  std::string
  format_bytes(const double bytes)
  {
    char text[64];
    if (bytes >= 1e9)
      std::snprintf(text, sizeof text, "%.3g GB", bytes / 1e9);
    else
      std::snprintf(text, sizeof text, "%.3g MB", bytes / 1e6);
    return text;
  }

  MemoryEstimate
  estimate_fe_memory(const std::vector<double> &cells_per_axis,
                     const unsigned int         degree,
                     const double               coupled_fraction,
                     const unsigned int         factorizations,
                     const bool                 iterative)
  {
    const std::size_t dimension = cells_per_axis.size();
    if (dimension != 2 && dimension != 3)
      throw std::logic_error("the sparse LU fill of a " + std::to_string(dimension) +
                             "D mesh is not calibrated (docs/stability.md)");
    MemoryEstimate e;
    e.factorizations = factorizations;
    const double p   = degree;
    e.n_cells        = 1;
    e.n_dofs         = 1;
    for (const double n : cells_per_axis)
    {
      e.n_cells *= n;
      e.n_dofs *= p * n + 1;
    }
    e.local_entries = e.n_dofs;
    for (std::size_t d = 0; d < cells_per_axis.size(); ++d)
      e.local_entries *= 2 * p + 1;
    e.operator_entries = std::max(
        e.local_entries, std::min(1.0, coupled_fraction) * e.n_dofs * e.n_dofs);
    e.factor_entries = dimension == 2
                           ? lu_fill_constant * e.n_dofs *
                                 std::log2(std::max(2.0, e.n_dofs)) * (2 * p + 1)
                           : lu_fill_constant_3d * std::pow(e.n_dofs, 4.0 / 3);
    // Only a jump kernel's operator (coupled_fraction > 0) is ever solved
    // densely; a local one on a tiny mesh can also hold half of n^2.
    if (coupled_fraction > 0 && solves_densely(e.n_dofs, e.operator_entries))
      e.dense_entries = e.n_dofs * e.n_dofs;
    e.bytes = bytes_per_pattern_entry * e.operator_entries +
              factorizations * bytes_per_lu_entry * e.factor_entries +
              8 * e.dense_entries + 8 * vectors * e.n_dofs;
    if (iterative)
    {
      e.iterative = true;
      // The neighbour pattern of Q_p on a tensor-product mesh is the tensor
      // product of the axes' patterns: n (p+1)^2 couplings per axis of n
      // cells, less the n - 1 shared vertex-vertex ones.
      double pattern_entries = 1;
      for (const double n : cells_per_axis)
        pattern_entries *= n * (p + 1) * (p + 1) - (n - 1);
      e.preconditioner_bytes = bytes_per_amg_entry * pattern_entries;
      e.bytes = bytes_per_pattern_entry * e.operator_entries + e.preconditioner_bytes +
                8 * (vectors + krylov_vectors) * e.n_dofs;
    }
    return e;
  }

  std::string
  MemoryEstimate::description() const
  {
    char text[256];
    if (iterative)
    {
      std::snprintf(text,
                    sizeof text,
                    "%.3g dofs on %.3g cells, %.3g matrix entries (%s), GMRES and its "
                    "preconditioner (%s): %s in all",
                    n_dofs,
                    n_cells,
                    operator_entries,
                    format_bytes(bytes_per_pattern_entry * operator_entries).c_str(),
                    format_bytes(preconditioner_bytes).c_str(),
                    format_bytes(bytes).c_str());
      return text;
    }
    std::snprintf(
        text,
        sizeof text,
        "%.3g dofs on %.3g cells, %.3g matrix entries (%s), sparse LU ~%.3g "
        "entries (%s)%s: %s in all",
        n_dofs,
        n_cells,
        operator_entries,
        format_bytes(bytes_per_pattern_entry * operator_entries).c_str(),
        factor_entries,
        format_bytes(factorizations * bytes_per_lu_entry * factor_entries).c_str(),
        dense_entries > 0
            ? (", dense LU (" + format_bytes(8 * dense_entries) + ")").c_str()
            : "",
        format_bytes(bytes).c_str());
    return text;
  }
} // namespace granbath
