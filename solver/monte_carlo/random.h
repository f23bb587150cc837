#pragma once
// Random streams of the master-equation Monte Carlo.
//
// PhiloxStream: a counter-based generator (Random123 Philox4x64-10) keyed by
// (seed, walker). A walker's k-th 64-bit draw is a pure function of
// (seed, walker, k), so a walker's trajectory does not depend on which thread
// runs it or in which order: results are bit-for-bit identical for any number of
// threads. Normals by a 256-layer ziggurat (Marsaglia & Tsang 2000, in the
// double-precision form of Doornik 2005), exponentials by -log(U).
//
// MersenneStream: the same interface on std::mt19937 + std::normal_distribution,
// seeded from (seed, walker) through std::seed_seq; it exists so the benchmark can
// run the very same engine with a conventional generator and report the ratio.
//
// Every stream provides uniform() in [0,1), uniform_positive() in (0,1],
// normal() ~ N(0,1) and exponential() ~ Exp(1).

#include <Random123/philox.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>

namespace granbath::monte_carlo
{
  namespace ziggurat
  {
    /// Number of layers. The index is drawn from the low 8 bits of a 64-bit word.
    constexpr unsigned int n_layers = 256;

    /// Layer abscissae x[0..n_layers] (x[0] is the pseudo-width V/f(R) of the
    /// base strip, x[1] = R, x[n_layers] = 0) and the ratios x[i+1]/x[i].
    struct Tables
    {
      std::array<double, n_layers + 1> x;
      std::array<double, n_layers>     ratio;
      double                           tail_start; ///< R
    };

    /// The tables of the normal density exp(-x^2/2) on x >= 0, computed once
    /// (thread-safe static initialisation) with R solved to round-off so that every
    /// layer has exactly the same area.
    const Tables &
    tables();

    /// The same for the exponential density exp(-x).
    const Tables &
    exponential_tables();
  } // namespace ziggurat

  /// Map a 64-bit word to a double in [0, 1) (53 random bits).
  inline double
  to_unit_interval(const std::uint64_t bits)
  {
    return static_cast<double>(bits >> 11) * 0x1.0p-53;
  }

  /// Map a 64-bit word to a double in (0, 1].
  inline double
  to_unit_interval_positive(const std::uint64_t bits)
  {
    return static_cast<double>((bits >> 11) + 1) * 0x1.0p-53;
  }

  class PhiloxStream
  {
  public:
    /// Blocks generated per refill: independent counters, so the CPU overlaps
    /// them, and the refill branch is taken once per 4 * n_buffered draws.
    static constexpr unsigned int n_buffered = 8;

    PhiloxStream(const std::uint64_t seed, const std::uint64_t walker)
        : zig(ziggurat::tables()), zig_exp(ziggurat::exponential_tables())
    {
      key      = {{seed, walker}};
      next_ctr = 0;
      position = 4 * n_buffered;
    }

    /// Number of 64-bit words drawn so far (the k-th draw is word k of the
    /// stream, whatever the buffering).
    std::uint64_t
    n_draws() const
    {
      return 4 * (next_ctr - n_buffered) + position;
    }

    std::uint64_t
    next_bits()
    {
      if (__builtin_expect(position == 4 * n_buffered, 0))
        refill();
      return words[position++];
    }

    double
    uniform()
    {
      return to_unit_interval(next_bits());
    }

    double
    uniform_positive()
    {
      return to_unit_interval_positive(next_bits());
    }

    /// Exp(1) by a 256-layer ziggurat; the tail beyond R is R + Exp(1)
    /// (memorylessness), so no logarithm is ever taken. The rectangle test (98.9%
    /// of the calls) is inlined, the rest is out of line.
    double
    exponential()
    {
      const std::uint64_t bits = next_bits();
      const unsigned int  i    = bits & 0xFF;
      const double        u    = to_unit_interval(bits);
      if (__builtin_expect(u < zig_exp.ratio[i], 1))
        return u * zig_exp.x[i];
      return exponential_slow(i, u);
    }

    /// N(0,1) by a 256-layer ziggurat: bits 0-7 choose the layer, bits 11-63 give
    /// a uniform in [-1, 1). The rectangle test (98.8%) is inlined.
    double
    normal()
    {
      const std::uint64_t bits = next_bits();
      const unsigned int  i    = bits & 0xFF;
      const double        u    = 2.0 * to_unit_interval(bits) - 1.0;
      if (__builtin_expect(std::abs(u) < zig.ratio[i], 1))
        return u * zig.x[i];
      return normal_slow(i, u);
    }

  private:
    [[gnu::noinline]] void
    refill()
    {
      for (unsigned int b = 0; b < n_buffered; ++b)
      {
        const r123::Philox4x64::ctr_type ctr{{next_ctr + b, 0, 0, 0}};
        const r123::Philox4x64::ctr_type out = generator(ctr, key);
        for (unsigned int j = 0; j < 4; ++j)
          words[4 * b + j] = out.v[j];
      }
      next_ctr += n_buffered;
      position = 0;
    }

    [[gnu::noinline]] double
    exponential_slow(unsigned int i, double u)
    {
      double offset = 0.0;
      for (;;)
      {
        if (u < zig_exp.ratio[i])
          return offset + u * zig_exp.x[i];
        if (i == 0)
          offset += zig_exp.tail_start; // beyond R: R + Exp(1)
        else
        {
          // Wedge between layers i and i+1: accept under the density.
          const double x  = u * zig_exp.x[i];
          const double f0 = std::exp(x - zig_exp.x[i]);     // f(x_i)/f(x)
          const double f1 = std::exp(x - zig_exp.x[i + 1]); // f(x_{i+1})/f(x)
          if (f1 + uniform() * (f0 - f1) < 1.0)
            return offset + x;
        }
        const std::uint64_t bits = next_bits();
        i                        = bits & 0xFF;
        u                        = to_unit_interval(bits);
      }
    }

    [[gnu::noinline]] double
    normal_slow(unsigned int i, double u)
    {
      for (;;)
      {
        if (std::abs(u) < zig.ratio[i])
          return u * zig.x[i];
        if (i == 0)
          return normal_tail(u < 0.0);
        // Wedge between layers i and i+1: accept under the density.
        const double xx = u * zig.x[i];
        const double f0 = std::exp(-0.5 * (zig.x[i] * zig.x[i] - xx * xx));
        const double f1 = std::exp(-0.5 * (zig.x[i + 1] * zig.x[i + 1] - xx * xx));
        if (f1 + uniform() * (f0 - f1) < 1.0)
          return xx;
        const std::uint64_t bits = next_bits();
        i                        = bits & 0xFF;
        u                        = 2.0 * to_unit_interval(bits) - 1.0;
      }
    }

    double
    normal_tail(const bool negative)
    {
      // Marsaglia (1964): exact sample of |z| > R.
      const double r = zig.tail_start;
      double       x, y;
      do
      {
        x = std::log(uniform_positive()) / r;
        y = std::log(uniform_positive());
      } while (-2.0 * y < x * x);
      return negative ? x - r : r - x;
    }

    const ziggurat::Tables                   &zig;
    const ziggurat::Tables                   &zig_exp;
    r123::Philox4x64                          generator;
    r123::Philox4x64::key_type                key;
    std::uint64_t                             next_ctr;
    unsigned int                              position;
    std::array<std::uint64_t, 4 * n_buffered> words;
  };

  class MersenneStream
  {
  public:
    MersenneStream(const std::uint64_t seed, const std::uint64_t walker)
    {
      std::seed_seq seq{static_cast<std::uint32_t>(seed),
                        static_cast<std::uint32_t>(seed >> 32),
                        static_cast<std::uint32_t>(walker),
                        static_cast<std::uint32_t>(walker >> 32)};
      engine.seed(seq);
    }

    double
    uniform()
    {
      // libstdc++'s generate_canonical can round up to 1 (LWG 2524): redraw.
      for (;;)
      {
        const double u = std::generate_canonical<double, 53>(engine);
        if (u < 1.0)
          return u;
      }
    }

    double
    uniform_positive()
    {
      return 1.0 - uniform();
    }

    double
    exponential()
    {
      return -std::log(uniform_positive());
    }

    double
    normal()
    {
      return gauss(engine);
    }

  private:
    std::mt19937                     engine;
    std::normal_distribution<double> gauss;
  };
} // namespace granbath::monte_carlo
