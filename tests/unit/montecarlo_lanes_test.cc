// The lock-step engine (lanes.h) against a scalar walker written from the stream
// layout its header documents: every walker, whichever lane runs it and whenever
// it starts, must follow exactly (bit for bit) the trajectory of the same walker
// run alone, with 2 and 4 lanes, in both the default (SSE2) and the AVX2
// lowering of the vectors.
// Walkers start mid-buffer, end segments at different events, take the
// ziggurat's slow paths and the std::expm1 branch: every bookkeeping path runs.
// The same for d = 2 (disks) and d = 3 (spheres), whose events differ in their
// words and their collision rule.
#include "monte_carlo/lanes.h"

#include <kernels/gas.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace granbath;
using namespace granbath::monte_carlo;
using internal::EventModel;

namespace
{
  /// The initial velocity of every walker: offset + 0.1 N(0, 1) per component.
  constexpr double start_offset[3] = {0.01, -0.02, 0.03};

  /// The stream layout of an event (lanes.h): its words, the ziggurat normals
  /// at words 1 .. n_normals, then the mixture and direction uniforms.
  template <int dim> struct Layout;
  template <> struct Layout<2>
  {
    static constexpr unsigned int n_words = 8, n_normals = 6, mixture = 6,
                                  direction = 7;
  };
  template <> struct Layout<3>
  {
    static constexpr unsigned int n_words = 14, n_normals = 10, mixture = 11,
                                  direction = 12;
  };

  /// One walker alone, scalar: draws the words of stream 0 of each event,
  /// ziggurat slow paths and the initial velocity from stream 1.
  template <class Blocks, int dim> struct ScalarWalker
  {
    CounterStream<Blocks> main, aux;
    Vec<dim>              V;
    double collisions = 0, candidates = 0, cap_events = 0, violations = 0;

    ScalarWalker(const std::uint64_t seed, const std::uint64_t walker)
        : main(seed, walker, 0), aux(seed, walker, 1)
    {
      for (int i = 0; i < dim; ++i)
        V[i] = start_offset[i] + 0.1 * aux.normal();
    }

    static double
    norm2(const Vec<dim> &x)
    {
      double sum = x[0] * x[0];
      for (int i = 1; i < dim; ++i)
        sum += x[i] * x[i];
      return sum;
    }

    /// One event within a segment with \p remaining left; true if it ends there.
    bool
    event(const EventModel<dim> &m, double &remaining)
    {
      using L           = Layout<dim>;
      const auto   &zig = ziggurat::tables(), &zig_exp = ziggurat::exponential_tables();
      std::uint64_t w[L::n_words];
      for (auto &x : w)
        x = main.next_bits();
      double e;
      {
        const unsigned int i = w[0] & ziggurat::layer_mask;
        const double       u = to_unit_interval(w[0]);
        e = u < zig_exp.ratio[i] ? u * zig_exp.x[i] : aux.exponential_slow(i, u);
      }
      double n[L::n_normals];
      for (unsigned int j = 0; j < L::n_normals; ++j)
      {
        const unsigned int i = w[1 + j] & ziggurat::layer_mask;
        const double       u = to_symmetric_interval(w[1 + j]);
        n[j] = std::abs(u) < zig.ratio[i] ? u * zig.x[i] : aux.normal_slow(i, u);
      }
      const CollisionSampler<dim> &s = m.sampler;
      Vec<dim>                     c;
      for (int i = 0; i < dim; ++i)
        c[i] = V[i] - s.u[i];
      const double B         = std::sqrt(norm2(c)) + m.margin;
      const double tau       = e / (s.surface * s.chi * (B + s.mean_speed));
      const bool   last      = !m.bath || remaining <= m.cap;
      const double horizon   = last ? remaining : m.cap;
      const bool   candidate = tau < horizon;
      const double h         = candidate ? tau : horizon;
      if (m.bath)
      {
        m.ou.template advance<double, dim>(V, expm1_nonpositive(-m.ou.rate * h), n);
        for (int i = 0; i < dim; ++i)
          c[i] = V[i] - s.u[i];
        violations += candidate && norm2(c) > B * B;
      }
      // Normals: the OU noise (d), the partner (d + 1), the azimuth (3D: 3).
      typename CollisionSampler<dim>::template Variates<double> r;
      for (int i = 0; i <= dim; ++i)
        r.z[i] = n[dim + i];
      for (std::size_t i = 0; i < r.azimuth.size(); ++i)
        r.azimuth[i] = n[2 * dim + 1 + i];
      r.mixture   = to_unit_interval(w[L::mixture]);
      r.direction = to_unit_interval(w[L::direction]);
      Vec<dim>   dV;
      const bool hit = s.template candidate<double>(c, B, r, dV) && candidate;
      if (hit)
        for (int i = 0; i < dim; ++i)
          V[i] += dV[i];
      remaining -= h;
      collisions += hit;
      candidates += candidate;
      cap_events += !candidate && !last;
      return !candidate && last;
    }
  };

  struct Trajectory
  {
    std::vector<double> V; ///< V's components at every segment end
    double              collisions = 0, candidates = 0, cap_events = 0, violations = 0;
    double              aux_draws = 0; ///< of stream 1 (reference only)
  };

  /// The scene: M = 5, drifting gas.
  template <int dim>
  kernels::PhysicalParameters
  parameters()
  {
    kernels::PhysicalParameters p;
    p.dimension         = dim;
    p.intruder_mass     = 5.0;
    p.gas_mean_velocity = {{0.05, -0.02, dim == 3 ? 0.03 : 0.0}};
    return p;
  }

  /// Time unit of the segments: the mean time between candidates.
  template <int dim>
  double
  candidate_time()
  {
    const auto                  p = parameters<dim>();
    const CollisionSampler<dim> s(p, kernels::gas_state(p));
    return 1.0 / s.candidate_rate(0.0);
  }

  /// Segments of walker w: lengths vary with w so lanes finish at different events.
  unsigned int
  n_segments(const std::uint64_t w)
  {
    return 3 + w % 5;
  }
  template <int dim>
  double
  segment_length(const std::uint64_t w, const unsigned int s)
  {
    return (10.0 + 7.0 * ((w + s) % 3)) * candidate_time<dim>();
  }

  template <class Blocks, int dim>
  Trajectory
  alone(const EventModel<dim> &m, const std::uint64_t seed, const std::uint64_t w)
  {
    ScalarWalker<Blocks, dim> walker(seed, w);
    Trajectory                t;
    for (unsigned int s = 0; s < n_segments(w); ++s)
    {
      double remaining = segment_length<dim>(w, s);
      while (!walker.event(m, remaining))
      {
      }
      for (int i = 0; i < dim; ++i)
        t.V.push_back(walker.V[i]);
    }
    t.collisions = walker.collisions;
    t.candidates = walker.candidates;
    t.cap_events = walker.cap_events;
    t.violations = walker.violations;
    t.aux_draws  = static_cast<double>(walker.aux.n_draws());
    return t;
  }

  /// Walkers 0..n-1 through the lanes, each lane taking the next walker when
  /// its walker is done. \p event runs one lock-step event.
  template <class Blocks, unsigned int W, int dim, class Event>
  std::vector<Trajectory>
  in_lanes(const std::uint64_t seed, const std::uint64_t n, Event event)
  {
    internal::Lanes<Blocks, W, dim> lanes(seed);
    std::vector<Trajectory>         t(n);
    std::uint64_t                   next = 0, segment[W] = {};
    unsigned int                    n_live = 0;
    const auto                      take   = [&](const unsigned int k)
    {
      if (next == n)
      {
        lanes.stop(k);
        return false;
      }
      lanes.start(k, next);
      for (int i = 0; i < dim; ++i)
        lanes.V[i][k] = start_offset[i] + 0.1 * lanes.auxiliary(k).normal();
      lanes.remaining[k] = segment_length<dim>(next, 0);
      segment[k]         = 0;
      ++next;
      return true;
    };
    for (unsigned int k = 0; k < W; ++k)
      n_live += take(k);
    while (n_live > 0)
    {
      event(lanes);
      for (unsigned int k = 0; k < W; ++k)
        if (lanes.live[k] && lanes.segment_over[k] != 0)
        {
          const std::uint64_t w = lanes.walker[k];
          for (int i = 0; i < dim; ++i)
            t[w].V.push_back(lanes.V[i][k]);
          if (++segment[k] < n_segments(w))
          {
            lanes.remaining[k] = segment_length<dim>(w, segment[k]);
            continue;
          }
          t[w].collisions = lanes.collisions[k];
          t[w].candidates = lanes.candidates[k];
          t[w].cap_events = lanes.cap_events[k];
          t[w].violations = lanes.violations[k];
          n_live -= !take(k);
        }
    }
    return t;
  }

  /// A bath with a long candidate horizon (a h beyond the Taylor range of expm1
  /// happens) and a small bound margin (violations happen and are counted alike).
  template <int dim>
  EventModel<dim>
  model(const bool bath)
  {
    const kernels::PhysicalParameters p   = parameters<dim>();
    const auto                        gas = kernels::gas_state(p);
    EventModel<dim>                   m;
    m.bath    = bath;
    m.sampler = CollisionSampler<dim>(p, gas);
    m.ou      = BathTransition(p);
    // Horizons of a few candidate times; the bath rate raised so that a h
    // leaves the Taylor range of expm1 at the longer ones.
    m.ou.rate = 0.05 / candidate_time<dim>();
    m.cap     = bath ? 2.0 * candidate_time<dim>() : 0.0;
    m.margin  = bath ? 0.5 * std::sqrt(m.ou.variance) : 0.0;
    return m;
  }

  template <class Blocks, unsigned int W, int dim, bool Bath>
  [[gnu::noinline]] void
  generic_event(internal::Lanes<Blocks, W, dim> &lanes, const EventModel<dim> &m)
  {
    lanes.template event<Bath>(m);
  }

#if defined(__x86_64__)
  template <class Blocks, unsigned int W, int dim, bool Bath>
  [[gnu::target("avx2"), gnu::noinline]] void
  avx2_event(internal::Lanes<Blocks, W, dim> &lanes, const EventModel<dim> &m)
  {
    lanes.template event<Bath>(m);
  }
#endif

  /// The runs of walkers 0..n-1 through W lanes, with each lowering.
  template <class Blocks, unsigned int W, int dim, bool Bath>
  void
  add_runs(const EventModel<dim>                &m,
           const std::uint64_t                   seed,
           const std::uint64_t                   n,
           std::vector<std::vector<Trajectory>> &runs)
  {
    using L = internal::Lanes<Blocks, W, dim>;
    runs.push_back(in_lanes<Blocks, W, dim>(
        seed, n, [&](L &l) { generic_event<Blocks, W, dim, Bath>(l, m); }));
#if defined(__x86_64__)
    if (__builtin_cpu_supports("avx2"))
      runs.push_back(in_lanes<Blocks, W, dim>(
          seed, n, [&](L &l) { avx2_event<Blocks, W, dim, Bath>(l, m); }));
#endif
  }

  template <class Blocks, bool Bath, int dim = 2>
  void
  check()
  {
    const EventModel<dim>   m    = model<dim>(Bath);
    const std::uint64_t     seed = 2024;
    const std::uint64_t     n    = 23; // not a multiple of the lanes
    std::vector<Trajectory> ref;
    for (std::uint64_t w = 0; w < n; ++w)
      ref.push_back(alone<Blocks, dim>(m, seed, w));

    std::vector<std::vector<Trajectory>> runs;
    add_runs<Blocks, 2, dim, Bath>(m, seed, n, runs);
    add_runs<Blocks, 4, dim, Bath>(m, seed, n, runs);
    double total_candidates = 0, total_caps = 0, total_violations = 0, slow = 0;
    for (std::uint64_t w = 0; w < n; ++w)
    {
      slow += ref[w].aux_draws - dim; // beyond the initial velocity
      total_candidates += ref[w].candidates;
      total_caps += ref[w].cap_events;
      total_violations += ref[w].violations;
    }
    // The run must exercise what it claims to.
    EXPECT_GT(total_candidates, 1000);
    EXPECT_GT(slow, 20); // ziggurat draws that left the rectangles
    if (Bath)
    {
      EXPECT_GT(total_caps, 10);
      EXPECT_GT(total_violations, 0);
    }
    for (const auto &run : runs)
      for (std::uint64_t w = 0; w < n; ++w)
      {
        SCOPED_TRACE("walker " + std::to_string(w));
        ASSERT_EQ(run[w].V.size(), ref[w].V.size());
        for (std::size_t i = 0; i < ref[w].V.size(); ++i)
          EXPECT_EQ(run[w].V[i], ref[w].V[i]); // bitwise: no tolerance
        EXPECT_EQ(run[w].collisions, ref[w].collisions);
        EXPECT_EQ(run[w].candidates, ref[w].candidates);
        EXPECT_EQ(run[w].cap_events, ref[w].cap_events);
        EXPECT_EQ(run[w].violations, ref[w].violations);
      }
  }
} // namespace

TEST(LockStepEngine, PhiloxWalkersFollowTheirScalarTrajectoryWithBath)
{
  check<PhiloxBlocks, true>();
}

TEST(LockStepEngine, PhiloxWalkersFollowTheirScalarTrajectoryWithoutBath)
{
  check<PhiloxBlocks, false>();
}

#if R123_USE_AES_NI
TEST(LockStepEngine, ArsWalkersFollowTheirScalarTrajectoryWithBath)
{
  if (!cpu_has_aes_ni())
    GTEST_SKIP() << "this CPU has no AES-NI";
  check<ArsBlocks, true>();
}
#endif

TEST(LockStepEngine, SpheresPhiloxWalkersFollowTheirScalarTrajectoryWithBath)
{
  check<PhiloxBlocks, true, 3>();
}

TEST(LockStepEngine, SpheresPhiloxWalkersFollowTheirScalarTrajectoryWithoutBath)
{
  check<PhiloxBlocks, false, 3>();
}

#if R123_USE_AES_NI
TEST(LockStepEngine, SpheresArsWalkersFollowTheirScalarTrajectoryWithBath)
{
  if (!cpu_has_aes_ni())
    GTEST_SKIP() << "this CPU has no AES-NI";
  check<ArsBlocks, true, 3>();
}

TEST(LockStepEngine, SpheresArsWalkersFollowTheirScalarTrajectoryWithoutBath)
{
  if (!cpu_has_aes_ni())
    GTEST_SKIP() << "this CPU has no AES-NI";
  check<ArsBlocks, false, 3>();
}
#endif
