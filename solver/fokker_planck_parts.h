#pragma once
// What the files of FokkerPlanckProblem (solver/fokker_planck*.cc) share and
// nothing else includes.

#include <kernels/gas.h>

#include <deal.II/base/point.h>

#include <array>
#include <cmath>

namespace granbath
{
  /// |x| of a d-vector with std::hypot (no overflow or underflow of the
  /// squares; for d = 2 the digits of std::hypot(x, y)).
  template <int dim>
  inline double
  euclidean_norm(const std::array<double, dim> &x)
  {
    static_assert(dim == 2 || dim == 3, "velocity spaces have d = 2 or 3");
    if constexpr (dim == 2)
      return std::hypot(x[0], x[1]);
    else
      return std::hypot(x[0], x[1], x[2]);
  }

  /// |v - mean| in scaled units.
  template <int dim>
  inline double
  distance(const dealii::Point<dim> &v, const kernels::Vec<dim> &mean)
  {
    std::array<double, dim> d;
    for (unsigned int i = 0; i < dim; ++i)
      d[i] = v[i] - mean[i];
    return euclidean_norm<dim>(d);
  }

  /// (2 pi variance)^(d/2), the isotropic Gaussian's normalisation.
  template <int dim>
  inline double
  gaussian_normalisation(const double variance)
  {
    const double two_pi_variance = 2 * M_PI * variance;
    if constexpr (dim == 2)
      return two_pi_variance;
    else
      return two_pi_variance * std::sqrt(two_pi_variance);
  }

  /// The isotropic Gaussian density in scaled units: the Gaussian-ratio
  /// unknown's weight and the diagnostics' reference.
  template <int dim>
  inline double
  gaussian(const dealii::Point<dim> &v,
           const kernels::Vec<dim>  &mean,
           const double              variance)
  {
    double r2 = 0;
    for (unsigned int i = 0; i < dim; ++i)
      r2 += (v[i] - mean[i]) * (v[i] - mean[i]);
    return std::exp(-r2 / (2 * variance)) / gaussian_normalisation<dim>(variance);
  }
} // namespace granbath
