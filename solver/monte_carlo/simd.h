#pragma once
// Internal: fixed-width vectors of the lock-step engine (GCC vector extensions).
//
// Four doubles per vector, whatever the instruction set: GCC lowers the
// element-wise operations to one AVX2 or two SSE2 instructions. (Eight-wide
// vectors were slower on AVX2: GCC lowers their compares element by element.)
// Only IEEE-exact operations (+ - * /, sqrt, compares, selects) are used and no
// FMA, so every lowering rounds like the scalar code: the lock-step engine and
// a scalar walker give bit-identical results. The same templates (collision.h)
// take a double or a vector: compares give bool or a lane mask, `?:` selects.

#include <cmath>
#include <cstdint>
#include <type_traits>

// GCC warns that a 64-byte vector passed by value has another ABI with AVX-512
// than without; these functions are all inline, so no call crosses that line.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace granbath::monte_carlo::simd
{
  constexpr unsigned int width = 4;

  using vd = double __attribute__((vector_size(8 * width)));
  using vl = std::int64_t __attribute__((vector_size(8 * width)));
  using vu = std::uint64_t __attribute__((vector_size(8 * width)));

  /// A double or a vector with every element x.
  template <class T>
  inline T
  splat(const double x)
  {
    if constexpr (std::is_same_v<T, double>)
      return x;
    else
      return T{} + x;
  }

  inline double
  sqrt(const double x)
  {
    return std::sqrt(x);
  }

  /// Element-wise sqrt (GCC has no vector sqrt operator; this loop becomes
  /// vsqrtpd where the target has it).
  inline vd
  sqrt(const vd x)
  {
    vd r;
    for (unsigned int k = 0; k < width; ++k)
      r[k] = __builtin_sqrt(x[k]);
    return r;
  }

  inline bool
  any(const vl m)
  {
    std::int64_t r = 0;
    for (unsigned int k = 0; k < width; ++k)
      r |= m[k];
    return r != 0;
  }

  /// table[index[k]] for every element.
  inline vd
  gather(const double *table, const vu index)
  {
    vd r;
    for (unsigned int k = 0; k < width; ++k)
      r[k] = table[index[k]];
    return r;
  }
} // namespace granbath::monte_carlo::simd
