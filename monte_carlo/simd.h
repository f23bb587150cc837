#pragma once
// Internal: fixed-width vectors of the lock-step engine (GCC vector extensions).
//
// vd<W>, vl<W>, vu<W>: W doubles, int64 lane masks, uint64 words. The engine uses
// W = 4 where the CPU has AVX2 (one register) and W = 2 otherwise (one SSE2
// register): GCC lowers the element-wise operations to single instructions only
// when the vector fits a register; wider ones get their compares and selects
// split element by element, which is slower than scalar code.
// Only IEEE-exact operations (+ - * /, sqrt, compares, selects) are used and no
// FMA, so every lowering and width rounds like the scalar code: the lock-step
// engine and a scalar walker give bit-identical results. The same templates
// (collision.h) take a double or a vector: compares give bool or a lane mask,
// `?:` selects.

#include <cmath>
#include <cstdint>
#include <type_traits>

// A vector passed by value has another calling convention with AVX than without
// (GCC warns: -Wpsabi). Every function that takes or returns a vector is
// therefore always inlined (GRANBATH_SIMD_INLINE), here and in collision.h and
// lanes.h: no call with a vector argument ever crosses from the AVX2 version of
// the event loop into code compiled for SSE2, or the other way round.
#pragma GCC diagnostic ignored "-Wpsabi"

#define GRANBATH_SIMD_INLINE [[gnu::always_inline]] inline

namespace granbath::monte_carlo::simd
{
  template <unsigned int W> struct Vectors
  {
    typedef double        vd __attribute__((vector_size(8 * W)));
    typedef std::int64_t  vl __attribute__((vector_size(8 * W)));
    typedef std::uint64_t vu __attribute__((vector_size(8 * W)));
  };
  template <unsigned int W> using vd = typename Vectors<W>::vd;
  template <unsigned int W> using vl = typename Vectors<W>::vl;
  template <unsigned int W> using vu = typename Vectors<W>::vu;

  /// Elements of a vector (1 for a scalar).
  template <class T> constexpr unsigned int elements = sizeof(T) / 8;

  /// A double or a vector with every element x.
  template <class T>
  GRANBATH_SIMD_INLINE T
  splat(const double x)
  {
    if constexpr (std::is_same_v<T, double>)
      return x;
    else
      return T{} + x;
  }

  /// sqrt of a double, or element-wise (GCC has no vector sqrt operator; the
  /// loop becomes sqrtpd/vsqrtpd).
  template <class T>
  GRANBATH_SIMD_INLINE T
  sqrt(const T x)
  {
    if constexpr (std::is_same_v<T, double>)
      return std::sqrt(x);
    else
    {
      T r;
      for (unsigned int k = 0; k < elements<T>; ++k)
        r[k] = __builtin_sqrt(x[k]);
      return r;
    }
  }

  /// Whether any element of a lane mask is set.
  template <class M>
  GRANBATH_SIMD_INLINE bool
  any(const M m)
  {
    std::int64_t r = 0;
    for (unsigned int k = 0; k < elements<M>; ++k)
      r |= m[k];
    return r != 0;
  }

  /// table[index[k]] for every element.
  template <class U>
  GRANBATH_SIMD_INLINE auto
  gather(const double *table, const U index)
  {
    vd<elements<U>> r;
    for (unsigned int k = 0; k < elements<U>; ++k)
      r[k] = table[index[k]];
    return r;
  }
} // namespace granbath::monte_carlo::simd
