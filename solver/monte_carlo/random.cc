#include "random.h"

#include <cmath>
#include <stdexcept>

namespace granbath::monte_carlo::ziggurat
{
  namespace
  {
    // A decreasing density on x >= 0 with f(0) = 1, its inverse and tail mass.
    struct Density
    {
      double (*f)(double);
      double (*inverse)(double);
      double (*tail)(double); ///< integral of f from R to infinity
    };

    const Density normal_density{
        [](const double x) { return std::exp(-0.5 * x * x); },
        [](const double y) { return std::sqrt(-2.0 * std::log(y)); },
        [](const double R)
        { return std::sqrt(M_PI / 2.0) * std::erfc(R / std::sqrt(2.0)); }};

    const Density exponential_density{[](const double x) { return std::exp(-x); },
                                      [](const double y) { return -std::log(y); },
                                      [](const double R) { return std::exp(-R); }};

    // Area of every layer for base abscissa R: the base strip is the rectangle
    // [0,R] x [0,f(R)] plus the tail beyond R.
    double
    layer_area(const Density &d, const double R)
    {
      return R * d.f(R) + d.tail(R);
    }

    // Build the layers upwards from R. Returns the mismatch at the top: zero when
    // the last layer closes exactly at f(0) = 1; positive when R is too small
    // (the layers overshoot the top early), negative when R is too large.
    double
    build(const Density &d, const double R, Tables &t)
    {
      const double V = layer_area(d, R);
      t.x[0]         = V / d.f(R);
      t.x[1]         = R;
      for (unsigned int i = 1; i + 1 < n_layers; ++i)
      {
        const double level = V / t.x[i] + d.f(t.x[i]);
        if (level >= 1.0)
          return 1.0 + (n_layers - i); // overshoot: R too small
        t.x[i + 1] = d.inverse(level);
      }
      t.x[n_layers] = 0.0;
      return V / t.x[n_layers - 1] + d.f(t.x[n_layers - 1]) - 1.0;
    }

    Tables
    make_tables(const Density &d, double lo, double hi)
    {
      Tables t{};
      // Bisection to round-off: the mismatch decreases monotonically with R.
      if (!(build(d, lo, t) > 0.0 && build(d, hi, t) < 0.0))
        throw std::logic_error("ziggurat: bracket for R does not hold");
      for (int it = 0; it < 200 && hi - lo > 0.0; ++it)
      {
        const double mid = 0.5 * (lo + hi);
        if (mid == lo || mid == hi)
          break;
        (build(d, mid, t) > 0.0 ? lo : hi) = mid;
      }
      build(d, hi, t);
      t.tail_start = hi;
      for (unsigned int i = 0; i < n_layers; ++i)
        t.ratio[i] = t.x[i + 1] / t.x[i];
      for (unsigned int i = 0; i <= n_layers; ++i)
        t.f[i] = d.f(t.x[i]);
      return t;
    }
  } // namespace

  const Tables &
  tables()
  {
    static const Tables t = make_tables(normal_density, 2.0, 5.0);
    return t;
  }

  const Tables &
  exponential_tables()
  {
    static const Tables t = make_tables(exponential_density, 5.0, 10.0);
    return t;
  }
} // namespace granbath::monte_carlo::ziggurat

namespace granbath::monte_carlo
{
  bool
  cpu_has_aes_ni()
  {
#if R123_USE_AES_NI
    return __builtin_cpu_supports("aes");
#else
    return false;
#endif
  }

  bool
  cpu_has_vaes512()
  {
#if R123_USE_AES_NI && defined(__x86_64__)
    return __builtin_cpu_supports("vaes") && __builtin_cpu_supports("avx512f");
#else
    return false;
#endif
  }
} // namespace granbath::monte_carlo
