#pragma once
// Internal: the lock-step event kernel of the walker engine (gas collisions on).
//
// W walkers ("lanes"; 4 with AVX2, 2 with SSE2) advance one event at a time
// together: every lane draws the same number of words from its own stream,
// computes its own event with the same arithmetic on vectors of W doubles
// (simd.h), and branches become selects. The engine compiles the event loop for
// SSE2 and for AVX2 (runtime dispatch); only IEEE-exact operations and no FMA
// are used, so results are bit-for-bit identical whichever runs, at any W. A lane whose
// walker is done takes the next walker; nothing a walker does depends on its
// neighbours.
//
// Per walker the random numbers are defined without reference to the lanes:
//   - stream 0 of the walker (CounterStream numbering), word n e + j, is draw j
//     of its event e. d = 2, n = 8: j = 0 waiting time (Exp(1), ziggurat), 1-2
//     the OU noise, 3-5 the partner normals, 6 the mixture (and thinning)
//     uniform, also drawn as a normal that is not used, 7 the direction
//     uniform. d = 3, n = 14: j = 0 waiting time, 1-3 the OU noise, 4-7 the
//     partner normals, 8-10 the azimuth normals, 11 the mixture uniform, 12
//     the direction uniform, 13 unused (n even keeps every event on a
//     two-word ARS block);
//   - stream 1 of the walker: the initial velocity (d normals), then every word
//     a ziggurat needs after its first one fails the rectangle test (about 1%
//     of the draws), in the order of the event's draws.
// Every event makes all its ziggurat draws, used or not (a horizon without a
// candidate uses none of the partner's), so the streams stay aligned.

#include "collision.h"
#include "random.h"
#include "simd.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <type_traits>

namespace granbath::monte_carlo::internal
{
  /// Everything an event needs, fixed for the run.
  template <int dim> struct EventModel
  {
    bool                  bath = false;
    CollisionSampler<dim> sampler;
    BathTransition        ou;
    double                cap    = 0; ///< candidate horizon with the bath
    double                margin = 0; ///< bound margin for a horizon of at most cap
  };

  template <class Blocks, unsigned int W, int dim = 2> class Lanes
  {
  public:
    /// The event's words (see the top of this file).
    static constexpr unsigned int words_per_event = dim == 2 ? 8 : 14;
    /// Ziggurat normals at words 1 .. n_normal_words (d = 2: the last is the
    /// mixture word too, its normal unused).
    static constexpr unsigned int n_normal_words    = dim == 2 ? 6 : 10;
    static constexpr unsigned int mixture_word      = dim == 2 ? 6 : 11;
    static constexpr unsigned int direction_word    = dim == 2 ? 7 : 12;
    static constexpr unsigned int events_per_refill = 4;
    static constexpr unsigned int buffer_words = words_per_event * events_per_refill;

    using vd = simd::vd<W>;
    using vl = simd::vl<W>;
    using vu = simd::vu<W>;

    explicit Lanes(const std::uint64_t stream_seed)
        : seed(stream_seed), zig(ziggurat::tables()),
          zig_exp(ziggurat::exponential_tables())
    {
      for (unsigned int k = 0; k < W; ++k)
      {
        live[k]   = false;
        walker[k] = 0;
        base[k]   = 0;
      }
      for (vd &x : V)
        x = vd{};
      remaining = measuring = vd{};
      segment_over          = vl{};
      collisions = candidates = cap_events = violations = vd{};
      measured_collisions = jump_squared = vd{};
      for (unsigned int p = 0; p < buffer_words; ++p)
        words[p] = vu{};
    }

    /// Start walker \p index in lane \p k (its event 0 is the lanes' next event).
    void
    start(const unsigned int k, const std::uint64_t index)
    {
      walker[k] = index;
      live[k]   = true;
      // Buffer position p holds word base + p of the walker: word 0 at `position`.
      base[k] = -static_cast<std::int64_t>(position);
      fill(k, position);
      aux[k].emplace(seed, index, 1);
      collisions[k] = candidates[k] = cap_events[k] = violations[k] = 0.0;
      measured_collisions[k] = jump_squared[k] = 0.0;
      remaining[k] = measuring[k] = 0.0;
    }

    void
    stop(const unsigned int k)
    {
      live[k] = false;
      aux[k].reset();
      remaining[k] = 0.0;
    }

    /// The lane's auxiliary stream (stream 1 of its walker).
    CounterStream<Blocks> &
    auxiliary(const unsigned int k)
    {
      return *aux[k];
    }

    /// One event of every lane. Afterwards segment_over[k] != 0 says whether
    /// lane k reached the end of its segment (V is then at that time).
    template <bool Bath>
    GRANBATH_SIMD_INLINE void
    event(const EventModel<dim> &m)
    {
      using simd::splat;
      const vu *w = &words[position];

      // 1. The seven ziggurat draws, rectangle test only.
      vd e, n[n_normal_words];
      vl slow[1 + n_normal_words];
      {
        const vu i = w[0] & ziggurat::layer_mask;
        const vd u = unit(w[0]);
        e          = u * simd::gather(zig_exp.x.data(), i);
        slow[0]    = u >= simd::gather(zig_exp.ratio.data(), i);
      }
      vl any_slow = slow[0];
      for (unsigned int j = 0; j < n_normal_words; ++j)
      {
        const vu i  = w[1 + j] & ziggurat::layer_mask;
        const vd u  = symmetric(w[1 + j]);
        const vd au = u < 0.0 ? -u : u;
        n[j]        = u * simd::gather(zig.x.data(), i);
        slow[1 + j] = au >= simd::gather(zig.ratio.data(), i);
        any_slow |= slow[1 + j];
      }
      if (__builtin_expect(simd::any(any_slow), 0))
        finish_slow_draws(w, slow, e, n);

      // 2. Bound, waiting time, horizon.
      const CollisionSampler<dim> &s          = m.sampler;
      const double                 rate_chi   = s.surface * s.chi;
      const double                 mean_speed = s.mean_speed;
      VecOf<vd, dim>               c;
      for (int i = 0; i < dim; ++i)
        c[i] = V[i] - s.u[i];
      const vd B         = simd::sqrt(norm2(c)) + m.margin;
      const vd tau       = e / (rate_chi * (B + mean_speed));
      const vl last      = Bath ? remaining <= m.cap : (vl{} == vl{});
      const vd horizon   = last ? remaining : splat<vd>(m.cap);
      const vl candidate = tau < horizon;
      const vd h         = candidate ? tau : horizon;

      // 3. The bath over h (exact OU transition), then the candidate.
      if constexpr (Bath)
      {
        const vd x   = -m.ou.rate * h;
        vd       em1 = expm1_taylor(x);
        const vl far = x <= expm1_taylor_limit;
        if (__builtin_expect(simd::any(far), 0))
          for (unsigned int k = 0; k < W; ++k)
            if (far[k])
              em1[k] = std::expm1(x[k]);
        m.ou.template advance<vd, dim>(V, em1, n);
        for (int i = 0; i < dim; ++i)
          c[i] = V[i] - s.u[i];
        violations +=
            (candidate & (norm2(c) > B * B)) ? splat<vd>(1.0) : splat<vd>(0.0);
      }
      typename CollisionSampler<dim>::template Variates<vd> r;
      for (int i = 0; i <= dim; ++i)
        r.z[i] = n[dim + i];
      for (std::size_t i = 0; i < r.azimuth.size(); ++i)
        r.azimuth[i] = n[2 * dim + 1 + i];
      r.mixture   = unit(w[mixture_word]);
      r.direction = unit(w[direction_word]);
      VecOf<vd, dim> dV;
      const vl       hit = s.candidate(c, B, r, dV) & candidate;
      for (int i = 0; i < dim; ++i)
      {
        dV[i] = hit ? dV[i] : splat<vd>(0.0);
        V[i] += dV[i];
      }
      remaining -= h;
      const vd one = splat<vd>(1.0), zero = splat<vd>(0.0);
      collisions += hit ? one : zero;
      candidates += candidate ? one : zero;
      cap_events += (candidate | last) ? zero : one;
      measured_collisions += hit ? measuring : zero;
      jump_squared += measuring * norm2(dV);
      segment_over = last & ~candidate;

      position += words_per_event;
      if (position == buffer_words)
        refill();
    }

    // Lane state (public: the engine's segment bookkeeping reads and writes it,
    // element k being lane k).
    bool           live[W];
    std::uint64_t  walker[W];
    VecOf<vd, dim> V;
    vd             remaining; ///< of the current segment
    vd             measuring; ///< 1 while measuring, else 0
    vl             segment_over;
    vd             collisions, candidates, cap_events, violations; ///< exact counts
    vd             measured_collisions, jump_squared;

  private:
    /// |x|^2, summed in component order (the scalar walkers' order).
    GRANBATH_SIMD_INLINE static vd
    norm2(const VecOf<vd, dim> &x)
    {
      vd sum = x[0] * x[0];
      for (int i = 1; i < dim; ++i)
        sum = sum + x[i] * x[i];
      return sum;
    }

    GRANBATH_SIMD_INLINE static vd
    unit(const vu bits)
    {
      return reinterpret_cast<vd>((bits >> 12) | 0x3FF0000000000000ull) - 1.0;
    }

    GRANBATH_SIMD_INLINE static vd
    symmetric(const vu bits)
    {
      return 2.0 * reinterpret_cast<vd>((bits >> 12) | 0x3FF0000000000000ull) - 3.0;
    }

    /// Words base + p, p = from .. buffer_words - 1, of lane k's walker.
    void
    fill(const unsigned int k, const unsigned int from)
    {
      constexpr unsigned int nw = Blocks::n_words;
      // Whole blocks first (independent counters: the CPU overlaps them).
      std::uint64_t       block[buffer_words + 2 * nw];
      const std::uint64_t first = static_cast<std::uint64_t>(base[k] + from);
      const std::uint64_t b0    = first / nw;
      const std::uint64_t b1    = (first + (buffer_words - from) - 1) / nw;
      for (std::uint64_t b = b0; b <= b1; ++b)
        Blocks::generate(seed, walker[k], b, 0, &block[nw * (b - b0)]);
      const std::uint64_t offset = first - nw * b0;
      for (unsigned int p = from; p < buffer_words; ++p)
        words[p][k] = block[offset + (p - from)];
    }

    [[gnu::noinline]] void
    refill()
    {
      position = 0;
#if R123_USE_AES_NI
      if constexpr (std::is_same_v<Blocks, ArsBlocks> && W == 4)
        if (vaes512)
          return refill_four_at_once();
#endif
      for (unsigned int k = 0; k < W; ++k)
        if (live[k])
        {
          base[k] += buffer_words;
          fill(k, 0);
        }
    }

#if R123_USE_AES_NI
    /// refill() for ARS with the four lanes' blocks in one AVX-512 register each
    /// (bitwise the same words). A refill starts on an event boundary, so every
    /// lane's first word is the first of a block.
    void
    refill_four_at_once()
    {
      static_assert(words_per_event % ArsBlocks::n_words == 0);
      std::uint64_t block[W], key[W];
      for (unsigned int k = 0; k < W; ++k)
      {
        base[k] += live[k] ? buffer_words : 0;
        block[k] = live[k] ? static_cast<std::uint64_t>(base[k]) / 2 : 0;
        key[k]   = live[k] ? walker[k] : 0;
      }
      static_assert(sizeof(vu) == W * sizeof(std::uint64_t));
      // At most 16 blocks per call: their 16 registers, the key's and the
      // counter's fit the 32 of AVX-512 (28 at once spilled: the 3D refill
      // took 14% of the time instead of 3%).
      constexpr unsigned int n_blocks = buffer_words / 2;
      constexpr unsigned int chunk    = n_blocks > 16 ? n_blocks / 2 : n_blocks;
      static_assert(n_blocks % chunk == 0 && chunk <= 16);
      auto *const out = reinterpret_cast<std::uint64_t *>(words);
      for (unsigned int c = 0; c < n_blocks; c += chunk)
      {
        std::uint64_t first[W];
        for (unsigned int k = 0; k < W; ++k)
          first[k] = block[k] + c;
        ArsBlocks::generate_four_walkers<chunk>(seed, key, first, 0, out + 2 * W * c);
      }
    }
#endif

    /// Complete the ziggurat draws that failed the rectangle test, in the order
    /// of the event's draws, from each lane's auxiliary stream.
    [[gnu::noinline]] void
    finish_slow_draws(const vu *w,
                      const vl (&slow)[1 + n_normal_words],
                      vd &e,
                      vd (&n)[n_normal_words])
    {
      for (unsigned int k = 0; k < W; ++k)
      {
        if (!live[k])
          continue;
        if (slow[0][k])
          e[k] = aux[k]->exponential_slow(w[0][k] & ziggurat::layer_mask,
                                          to_unit_interval(w[0][k]));
        for (unsigned int j = 0; j < n_normal_words; ++j)
          if (slow[1 + j][k])
            n[j][k] = aux[k]->normal_slow(w[1 + j][k] & ziggurat::layer_mask,
                                          to_symmetric_interval(w[1 + j][k]));
      }
    }

    std::uint64_t                        seed;
    bool                                 vaes512 = cpu_has_vaes512();
    const ziggurat::Tables              &zig;
    const ziggurat::Tables              &zig_exp;
    std::int64_t                         base[W];
    unsigned int                         position = 0;
    std::optional<CounterStream<Blocks>> aux[W];
    vu                                   words[buffer_words];
  };
} // namespace granbath::monte_carlo::internal
