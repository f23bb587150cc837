#pragma once
// The Maxwellian restricted to a cube, the exact stationary state of the
// boltzmann operator on a finite domain (jumps leaving it are dropped from
// gain and loss alike, and detailed balance holds inside).
#include <cmath>
#include <utility>

namespace granbath::testing
{
  /// T_tr/T - 1 and a2 of the d-dimensional Maxwellian at temperature T
  /// restricted to the cube |v_i| <= L thermal speeds sqrt(T/M): a product
  /// of d truncated normals, <x^2> = I2/I0, <x^4> = I4/I0 per component with
  /// I0 = sqrt(2 pi) erf(L/sqrt 2), I2 = I0 - 2 L e, I4 = 3 I2 - 2 L^3 e,
  /// e = exp(-L^2/2); a2 = <V^4>/((1 + 2/d) <V^2>^2) - 1.
  inline std::pair<double, double>
  truncated_maxwellian(const double L, const int d)
  {
    const double e  = std::exp(-0.5 * L * L);
    const double I0 = std::sqrt(2 * M_PI) * std::erf(L / std::sqrt(2.0));
    const double I2 = I0 - 2 * L * e, I4 = 3 * I2 - 2 * L * L * L * e;
    const double x2 = I2 / I0, x4 = I4 / I0;
    const double v2 = d * x2, v4 = d * x4 + d * (d - 1) * x2 * x2;
    return {x2 - 1, v4 / ((1 + 2.0 / d) * v2 * v2) - 1};
  }
} // namespace granbath::testing
