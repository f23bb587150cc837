#pragma once
// P along the V_x axis (every other component 0), for the run's plot and P_slice.csv
// (docs/plots.md); computed by FokkerPlanckProblem::density_slice.

#include <string>
#include <vector>

namespace granbath
{
  /// Physical units: V_x, the FE density P(V_x, 0) and the Langevin Gaussian
  /// at the theory's T_tr and mean velocity (the reference of the scaled
  /// units) at the same points.
  struct DensitySlice
  {
    std::vector<double> V_x, P, gaussian;
  };

  /// P_slice.csv: columns V_x,P,P_gaussian, and P_initial (the initial
  /// condition on the same points) when \p initial is given; 17 digits.
  std::string
  density_slice_csv(const DensitySlice &slice, const DensitySlice *initial = nullptr);
} // namespace granbath
