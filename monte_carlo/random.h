#pragma once
// Random streams of the master-equation Monte Carlo.
//
// CounterStream<Blocks>: a counter-based generator keyed by (seed, walker) with a
// stream number: word n of stream s of a walker is word n % Blocks::n_words of
// the block Blocks::generate(seed, walker, n / Blocks::n_words, s), a pure
// function of (seed, walker, s, n). A walker's trajectory therefore does not
// depend on which thread runs it, in which order, or beside which other walkers:
// results are bit-for-bit identical for any number of threads. Two block
// functions from Random123:
//   PhiloxBlocks: Philox4x64-10 (portable; counter (n, s, 0, 0), key (seed, walker));
//   ArsBlocks:    ARS-7 on AES-NI (x86-64 with AES-NI only; counter (n, s),
//                 key (seed, walker)), about 2x faster per word.
// Normals by a 512-layer ziggurat (Marsaglia & Tsang 2000, in the
// double-precision form of Doornik 2005), exponentials by a 512-layer ziggurat
// with an exact tail.
//
// MersenneStream: the same interface on std::mt19937 + std::normal_distribution,
// seeded from (seed, walker) through std::seed_seq; it exists so the benchmark can
// run the very same engine with a conventional generator and report the ratio.
//
// Every stream provides uniform() in [0,1), uniform_positive() in (0,1],
// normal() ~ N(0,1) and exponential() ~ Exp(1).

#include <Random123/philox.h>
#if R123_USE_AES_NI
#include <Random123/ars.h>
#endif

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

namespace granbath::monte_carlo
{
  namespace ziggurat
  {
    /// Number of layers. The index is drawn from the low 9 bits of a 64-bit word
    /// (the value takes bits 12-63). 512 rather than the classic 256: a draw
    /// leaves the rectangles half as often (~0.6%), which matters to the
    /// lock-step engine, and the tables (24 kB for both densities) still fit L1.
    constexpr unsigned int n_layers   = 512;
    constexpr unsigned int layer_mask = n_layers - 1;

    /// Layer abscissae x[0..n_layers] (x[0] is the pseudo-width V/f(R) of the
    /// base strip, x[1] = R, x[n_layers] = 0) and the ratios x[i+1]/x[i].
    struct Tables
    {
      std::array<double, n_layers + 1> x;
      std::array<double, n_layers>     ratio;
      std::array<double, n_layers + 1> f; ///< the density at x[i] (wedge tests)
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

    /// The base abscissa R of an n-layer ziggurat of exp(-x^2/2) or exp(-x)
    /// (the construction of tables(), for any n: the tests compare n = 256 with
    /// the published values).
    double
    normal_base_abscissa(unsigned int n);
    double
    exponential_base_abscissa(unsigned int n);
  } // namespace ziggurat

  /// A double in [1, 2) from the top 52 bits of a 64-bit word (exponent 0, the
  /// bits as mantissa): exact, and vectorisable (no integer-to-double conversion,
  /// which SSE2/AVX2 lack for 64-bit integers).
  inline double
  one_to_two(const std::uint64_t bits)
  {
    const std::uint64_t pattern = (bits >> 12) | 0x3FF0000000000000ull;
    double              d;
    std::memcpy(&d, &pattern, sizeof d);
    return d;
  }

  /// Map a 64-bit word to a double in [0, 1) (52 random bits, bits 12-63).
  inline double
  to_unit_interval(const std::uint64_t bits)
  {
    return one_to_two(bits) - 1.0;
  }

  /// Map a 64-bit word to a double in (0, 1].
  inline double
  to_unit_interval_positive(const std::uint64_t bits)
  {
    return 2.0 - one_to_two(bits);
  }

  /// Map a 64-bit word to a double in [-1, 1) (bits 12-63; bits 0-8 are left to
  /// the ziggurat's layer index).
  inline double
  to_symmetric_interval(const std::uint64_t bits)
  {
    return 2.0 * one_to_two(bits) - 3.0;
  }

  /// Blocks of Philox4x64-10: 4 words per counter.
  struct PhiloxBlocks
  {
    static constexpr unsigned int n_words = 4;
    static constexpr const char  *name    = "philox4x64-10";

    static void
    generate(const std::uint64_t seed,
             const std::uint64_t walker,
             const std::uint64_t block,
             const std::uint64_t stream,
             std::uint64_t      *out)
    {
      const r123::Philox4x64::ctr_type ctr{{block, stream, 0, 0}};
      const r123::Philox4x64::key_type key{{seed, walker}};
      const r123::Philox4x64::ctr_type r = r123::Philox4x64()(ctr, key);
      for (unsigned int j = 0; j < 4; ++j)
        out[j] = r.v[j];
    }
  };

#if R123_USE_AES_NI
  /// Blocks of ARS-7 (Random123's AES-round generator, 7 rounds, the library's
  /// default and above its Crush-resistant minimum of 5): 2 words per counter.
  /// Needs AES-NI: call only when cpu_has_aes_ni().
  struct ArsBlocks
  {
    static constexpr unsigned int n_words = 2;
    static constexpr const char  *name    = "ars-7";

    static void
    generate(const std::uint64_t seed,
             const std::uint64_t walker,
             const std::uint64_t block,
             const std::uint64_t stream,
             std::uint64_t      *out)
    {
      r123::ARS1xm128i::ctr_type ctr;
      r123::ARS1xm128i::key_type key;
      ctr.v[0].m =
          _mm_set_epi64x(static_cast<long long>(stream), static_cast<long long>(block));
      key.v[0].m =
          _mm_set_epi64x(static_cast<long long>(walker), static_cast<long long>(seed));
      _mm_storeu_si128(reinterpret_cast<__m128i *>(out),
                       r123::ARS1xm128i()(ctr, key).v[0].m);
    }

    /// Blocks block[k] .. block[k] + n_blocks - 1 of four walkers (one seed and
    /// stream), by VAES on 512-bit registers (one walker per 128-bit lane, the
    /// n_blocks chains interleaved), stored lane-major: out[4 (2 j + i) + k] is
    /// word i of block block[k] + j of walker[k], bit for bit what generate()
    /// gives (the same AES rounds and Weyl key schedule as Random123's
    /// ars1xm128i_R with 7 rounds). Call only when cpu_has_vaes512().
    template <unsigned int n_blocks>
    [[gnu::target("avx512f,vaes")]] static void
    generate_four_walkers(const std::uint64_t  seed,
                          const std::uint64_t *walker,
                          const std::uint64_t *block,
                          const std::uint64_t  stream,
                          std::uint64_t       *out)
    {
      const auto s = static_cast<long long>(seed), t = static_cast<long long>(stream);
      const auto w = [&](const int k) { return static_cast<long long>(walker[k]); };
      const auto b = [&](const int k) { return static_cast<long long>(block[k]); };
      // 128-bit lane k: (low, high) = (block, stream) and (seed, walker).
      const __m512i key  = _mm512_set_epi64(w(3), s, w(2), s, w(1), s, w(0), s);
      const __m512i ctr0 = _mm512_set_epi64(t, b(3), t, b(2), t, b(1), t, b(0));
      const __m512i step = _mm512_set_epi64(0, 1, 0, 1, 0, 1, 0, 1);
      const __m512i weyl = _mm512_set_epi64(0xBB67AE8584CAA73Bll,
                                            0x9E3779B97F4A7C15ll,
                                            0xBB67AE8584CAA73Bll,
                                            0x9E3779B97F4A7C15ll,
                                            0xBB67AE8584CAA73Bll,
                                            0x9E3779B97F4A7C15ll,
                                            0xBB67AE8584CAA73Bll,
                                            0x9E3779B97F4A7C15ll);
      static_assert(r123::ARS1xm128i::rounds == 7);
      __m512i v[n_blocks];
      __m512i ctr = ctr0;
      for (unsigned int j = 0; j < n_blocks; ++j)
      {
        v[j] = _mm512_xor_si512(ctr, key);
        ctr  = _mm512_add_epi64(ctr, step);
      }
      __m512i kk = key;
      for (int r = 1; r < 7; ++r)
      {
        kk = _mm512_add_epi64(kk, weyl);
        for (unsigned int j = 0; j < n_blocks; ++j)
          v[j] = _mm512_aesenc_epi128(v[j], kk);
      }
      kk = _mm512_add_epi64(kk, weyl);
      // (lane0 w0, lane0 w1, lane1 w0, ...) -> (w0 of lanes 0-3, w1 of lanes 0-3)
      const __m512i transpose = _mm512_set_epi64(7, 5, 3, 1, 6, 4, 2, 0);
      for (unsigned int j = 0; j < n_blocks; ++j)
        _mm512_storeu_si512(out + 8 * j,
                            _mm512_maskz_permutexvar_epi64(
                                0xFF, transpose, _mm512_aesenclast_epi128(v[j], kk)));
    }
  };
#endif

  /// Whether ArsBlocks::generate_four_walkers can run here (AES-NI build, VAES and
  /// AVX-512F CPU).
  bool
  cpu_has_vaes512();

  /// Whether this build has the ARS generator and this CPU can run it.
  bool
  cpu_has_aes_ni();

  template <class Blocks> class CounterStream
  {
  public:
    /// Words buffered per refill: independent counters, so the CPU overlaps
    /// them, and the refill branch is taken once per n_buffered draws.
    static constexpr unsigned int n_buffered = 32;
    static_assert(n_buffered % Blocks::n_words == 0);

    CounterStream(const std::uint64_t stream_seed,
                  const std::uint64_t walker_index,
                  const std::uint64_t stream_index = 0)
        : zig(ziggurat::tables()), zig_exp(ziggurat::exponential_tables()),
          seed(stream_seed), walker(walker_index), stream(stream_index)
    {
      next_block = 0;
      position   = n_buffered;
    }

    /// Number of 64-bit words drawn so far (the k-th draw is word k of the
    /// stream, whatever the buffering).
    std::uint64_t
    n_draws() const
    {
      return Blocks::n_words * next_block - n_buffered + position;
    }

    std::uint64_t
    next_bits()
    {
      if (__builtin_expect(position == n_buffered, 0))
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

    /// Exp(1) by the ziggurat; the tail beyond R is R + Exp(1)
    /// (memorylessness), so no logarithm is ever taken. The rectangle test (98.8%
    /// of the calls) is inlined, the rest is out of line.
    double
    exponential()
    {
      const std::uint64_t bits = next_bits();
      const unsigned int  i    = bits & ziggurat::layer_mask;
      const double        u    = to_unit_interval(bits);
      if (__builtin_expect(u < zig_exp.ratio[i], 1))
        return u * zig_exp.x[i];
      return exponential_slow(i, u);
    }

    /// N(0,1) by the ziggurat: bits 0-8 choose the layer, bits 12-63 give
    /// a uniform in [-1, 1). The rectangle test (99.2%) is inlined.
    double
    normal()
    {
      const std::uint64_t bits = next_bits();
      const unsigned int  i    = bits & ziggurat::layer_mask;
      const double        u    = to_symmetric_interval(bits);
      if (__builtin_expect(std::abs(u) < zig.ratio[i], 1))
        return u * zig.x[i];
      return normal_slow(i, u);
    }

    /// The rest of an Exp(1) draw whose first word (layer i, uniform u in [0,1))
    /// failed the rectangle test; further words come from this stream.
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
          const double f0 = zig_exp.f[i], f1 = zig_exp.f[i + 1];
          if (f1 + uniform() * (f0 - f1) < std::exp(-x))
            return offset + x;
        }
        const std::uint64_t bits = next_bits();
        i                        = bits & ziggurat::layer_mask;
        u                        = to_unit_interval(bits);
      }
    }

    /// The rest of a N(0,1) draw whose first word (layer i, u in [-1,1)) failed
    /// the rectangle test; further words come from this stream.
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
        const double f0 = zig.f[i], f1 = zig.f[i + 1];
        if (f1 + uniform() * (f0 - f1) < std::exp(-0.5 * xx * xx))
          return xx;
        const std::uint64_t bits = next_bits();
        i                        = bits & ziggurat::layer_mask;
        u                        = to_symmetric_interval(bits);
      }
    }

  private:
    [[gnu::noinline]] void
    refill()
    {
      for (unsigned int b = 0; b < n_buffered / Blocks::n_words; ++b)
        Blocks::generate(
            seed, walker, next_block + b, stream, &words[Blocks::n_words * b]);
      next_block += n_buffered / Blocks::n_words;
      position = 0;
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

    const ziggurat::Tables               &zig;
    const ziggurat::Tables               &zig_exp;
    std::uint64_t                         seed, walker, stream;
    std::uint64_t                         next_block;
    unsigned int                          position;
    std::array<std::uint64_t, n_buffered> words;
  };

  using PhiloxStream = CounterStream<PhiloxBlocks>;
#if R123_USE_AES_NI
  using ArsStream = CounterStream<ArsBlocks>;
#endif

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
