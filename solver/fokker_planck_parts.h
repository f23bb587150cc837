#pragma once
// What the files of FokkerPlanckProblem (solver/fokker_planck*.cc) share and
// nothing else includes.

#include <kernels/gas.h>

#include <deal.II/base/point.h>

#include <cmath>

namespace granbath
{
  /// The isotropic Gaussian density in scaled units: the Gaussian-ratio
  /// unknown's weight and the diagnostics' reference.
  inline double
  gaussian(const dealii::Point<2> &v, const kernels::Vec2 &mean, const double variance)
  {
    const double dx = v[0] - mean[0], dy = v[1] - mean[1];
    return std::exp(-(dx * dx + dy * dy) / (2 * variance)) / (2 * M_PI * variance);
  }
} // namespace granbath
