#include "random.h"

#include <cmath>
#include <stdexcept>
#include <vector>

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

    // Build n layers upwards from R into x[0..n]. Returns the mismatch at the
    // top: zero when the last layer closes exactly at f(0) = 1; positive when R
    // is too small (the layers overshoot the top early), negative when R is too
    // large.
    double
    build(const Density &d, const double R, const unsigned int n, double *x)
    {
      const double V = layer_area(d, R);
      x[0]           = V / d.f(R);
      x[1]           = R;
      for (unsigned int i = 1; i + 1 < n; ++i)
      {
        const double level = V / x[i] + d.f(x[i]);
        if (level >= 1.0)
          return 1.0 + (n - i); // overshoot: R too small
        x[i + 1] = d.inverse(level);
      }
      x[n] = 0.0;
      return V / x[n - 1] + d.f(x[n - 1]) - 1.0;
    }

    /// R for n layers by bisection to round-off (the mismatch decreases
    /// monotonically with R), and the abscissae x[0..n] for it.
    double
    solve(const Density &d, double lo, double hi, const unsigned int n, double *x)
    {
      if (!(build(d, lo, n, x) > 0.0 && build(d, hi, n, x) < 0.0))
        throw std::logic_error("ziggurat: bracket for R does not hold");
      for (int it = 0; it < 200 && hi - lo > 0.0; ++it)
      {
        const double mid = 0.5 * (lo + hi);
        if (mid == lo || mid == hi)
          break;
        (build(d, mid, n, x) > 0.0 ? lo : hi) = mid;
      }
      build(d, hi, n, x);
      return hi;
    }

    Tables
    make_tables(const Density &d, const double lo, const double hi)
    {
      Tables t{};
      t.tail_start = solve(d, lo, hi, n_layers, t.x.data());
      for (unsigned int i = 0; i < n_layers; ++i)
        t.ratio[i] = t.x[i + 1] / t.x[i];
      for (unsigned int i = 0; i <= n_layers; ++i)
        t.f[i] = d.f(t.x[i]);
      return t;
    }

    constexpr double normal_bracket[2]      = {2.0, 6.0};
    constexpr double exponential_bracket[2] = {5.0, 12.0};
  } // namespace

  double
  normal_base_abscissa(const unsigned int n)
  {
    std::vector<double> x(n + 1);
    return solve(normal_density, normal_bracket[0], normal_bracket[1], n, x.data());
  }

  double
  exponential_base_abscissa(const unsigned int n)
  {
    std::vector<double> x(n + 1);
    return solve(exponential_density,
                 exponential_bracket[0],
                 exponential_bracket[1],
                 n,
                 x.data());
  }

  const Tables &
  tables()
  {
    static const Tables t =
        make_tables(normal_density, normal_bracket[0], normal_bracket[1]);
    return t;
  }

  const Tables &
  exponential_tables()
  {
    static const Tables t = make_tables(
        exponential_density, exponential_bracket[0], exponential_bracket[1]);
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
