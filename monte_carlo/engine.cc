// The walker engine: exact event-driven simulation of independent walkers,
// partitioned into batches that threads claim; every batch's sums depend only on
// (seed, walkers of the batch), so results are bit-for-bit identical for any
// number of threads. With the gas on and a counter-based generator (ARS,
// Philox), a thread runs the lock-step engine of lanes.h (LaneRunner); the
// bath-only case and the mt19937 baseline run the scalar event loop (step(),
// run_group()).

#include "batch_sums.h"
#include "collision.h"
#include "lanes.h"
#include "monte_carlo.h"
#include "random.h"

#include <kernels/interrupt.h>
#include <kernels/kramers_moyal.h>
#include <kernels/langevin.h>
#include <kernels/stopwatch.h>

#include <fftw3.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <unistd.h>
#include <vector>

namespace granbath::monte_carlo
{
  namespace
  {
    /// The FFTW planner is not thread-safe; fftw_execute on distinct plans is.
    std::mutex fftw_planner_mutex;

    /// Everything a walker needs, fixed for the run.
    /// The event's part (bath, sampler, OU transition, cap and margin) is what
    /// the lock-step kernel takes.
    template <int dim> struct Model : internal::EventModel<dim>
    {
      static constexpr int dimension    = dim;
      bool                 gas          = false;
      double               u_norm       = 0; ///< |u|
      double               bound_sigmas = 0;
      Vec<dim>             initial_mean{};
      double               initial_deviation = 0;

      /// How far |V - u| can move over a horizon h under the bath: the drift
      /// towards 0 moves c = V - u by at most |u| (1 - e^{-a h}) (and contracts
      /// it), the noise by bound_sigmas of its standard deviations.
      double
      margin_for(const double h) const
      {
        const double em1 = expm1_nonpositive(-this->ou.rate * h);
        return u_norm * (-em1) +
               bound_sigmas * std::sqrt(this->ou.variance * (-em1) * (2.0 + em1));
      }
    };

    struct Plan
    {
      double        burn_in_time, burn_in_chunk, sample_interval;
      std::uint64_t n_burn_in_chunks, n_samples;
      unsigned int  n_lags, n_bins;
      double        histogram_half_width;
      std::size_t   fft_length;
    };

    struct Counters
    {
      std::uint64_t collisions = 0, measured_collisions = 0, candidates = 0,
                    cap_events = 0, violations = 0;
      double jump_squared = 0;
    };

    /// One walker: its own random stream, velocity and counters.
    template <class Rng, int dim> struct Walker
    {
      Rng      rng;
      Vec<dim> V;
      Counters n;
      internal::BatchSums
          sums; ///< this walker's scalar sums (no histogram/correlation)

      Walker(const std::uint64_t seed, const std::uint64_t index) : rng(seed, index)
      {
      }
    };

    /// One event of a walker within a segment of \p remaining time: a candidate
    /// collision (thinning), or the end of a capped horizon, or the end of the
    /// segment. Gas collisions by thinning, the bath by its exact transition; see
    /// docs/monte_carlo.md for why this is exact. Returns true when the segment
    /// is over (V is then at its end).
    /// |x|^2, summed in component order.
    template <int dim>
    double
    norm2(const Vec<dim> &x)
    {
      double sum = x[0] * x[0];
      for (int i = 1; i < dim; ++i)
        sum = sum + x[i] * x[i];
      return sum;
    }

    template <class Rng, int dim>
    inline bool
    step(const Model<dim> &m,
         Walker<Rng, dim> &w,
         double           &remaining,
         const bool        measuring)
    {
      const CollisionSampler<dim> &s = m.sampler;
      Vec<dim>                     c;
      for (int i = 0; i < dim; ++i)
        c[i] = w.V[i] - s.u[i];
      // The horizon: the cap, or what is left of the segment if that is shorter
      // (then the margin is that of the shorter horizon). Without the bath V is
      // constant between collisions: no cap, and B = |c| is exact.
      const bool   last    = !(m.bath && m.cap < remaining);
      const double horizon = last ? remaining : m.cap;
      const double margin  = m.bath ? (last ? m.margin_for(remaining) : m.margin) : 0.0;
      const double B       = std::sqrt(norm2<dim>(c)) + margin;
      const double lambda  = s.candidate_rate(B);
      const double tau     = w.rng.exponential() / lambda;
      if (tau >= horizon)
      {
        // No candidate before the horizon (memoryless: nothing is lost by
        // redrawing after it with a fresh bound).
        if (m.bath)
          m.ou.advance(w.V, horizon, w.rng);
        if (last)
          return true;
        remaining -= horizon;
        ++w.n.cap_events;
        return false;
      }
      remaining -= tau;
      ++w.n.candidates;
      if (m.bath)
      {
        m.ou.advance(w.V, tau, w.rng);
        for (int i = 0; i < dim; ++i)
          c[i] = w.V[i] - s.u[i];
        if (norm2<dim>(c) > B * B)
          ++w.n.violations;
      }
      Vec<dim> dV;
      if (s.try_collision(c, B, w.rng, dV))
      {
        for (int i = 0; i < dim; ++i)
          w.V[i] += dV[i];
        ++w.n.collisions;
        if (measuring)
        {
          ++w.n.measured_collisions;
          w.n.jump_squared += norm2<dim>(dV);
        }
      }
      return false;
    }

    /// Walkers advanced together. Each walker's event chain is serial (every
    /// event needs the velocity the previous one left), so one walker per core
    /// leaves the CPU waiting on latencies (sqrt, division, the OU step);
    /// interleaving the events of a few independent walkers fills those gaps.
    /// Every walker still draws from its own stream in its own order, so results
    /// do not depend on the interleaving.
    constexpr unsigned int n_lanes = 4;

    /// Advance walkers lanes[0, n) by \p duration each.
    template <class Rng, int dim>
    void
    advance_lanes(const Model<dim>       &m,
                  Walker<Rng, dim> *const lanes[],
                  const unsigned int      n,
                  const double            duration,
                  const bool              measuring)
    {
      if (!m.gas)
      {
        for (unsigned int k = 0; k < n; ++k)
          m.ou.advance(lanes[k]->V, duration, lanes[k]->rng);
        return;
      }
      double       remaining[n_lanes];
      unsigned int active = 0;
      for (unsigned int k = 0; k < n; ++k)
      {
        remaining[k] = duration;
        active |= 1u << k;
      }
      while (active != 0)
        for (unsigned int k = 0; k < n_lanes; ++k)
          if ((active >> k) & 1u)
            if (step(m, *lanes[k], remaining[k], measuring))
              active &= ~(1u << k);
    }

    /// Per-thread scratch: the walker's velocity series and FFTW buffers/plans.
    class Workspace
    {
    public:
      Workspace(const std::size_t  n_samples,
                const std::size_t  fft_length,
                const unsigned int dimension,
                const unsigned int n_series = n_lanes)
          : x(n_series), y(n_series), z(n_series), length(fft_length)
      {
        for (unsigned int k = 0; k < n_series; ++k)
        {
          x[k].resize(n_samples);
          y[k].resize(n_samples);
          if (dimension == 3)
            z[k].resize(n_samples);
        }
        buffer = fftw_alloc_complex(length);
        std::lock_guard<std::mutex> lock(fftw_planner_mutex);
        forward = fftw_plan_dft_1d(
            static_cast<int>(length), buffer, buffer, FFTW_FORWARD, FFTW_ESTIMATE);
        backward = fftw_plan_dft_1d(
            static_cast<int>(length), buffer, buffer, FFTW_BACKWARD, FFTW_ESTIMATE);
      }
      ~Workspace()
      {
        std::lock_guard<std::mutex> lock(fftw_planner_mutex);
        fftw_destroy_plan(forward);
        fftw_destroy_plan(backward);
        fftw_free(buffer);
      }
      Workspace(const Workspace &) = delete;
      Workspace &
      operator=(const Workspace &) = delete;

      /// Adds sum_i (x_i x_{i+l} + y_i y_{i+l} + z_i z_{i+l}), l = 0..n_lags, to
      /// \p out (z in 3D only).
      void
      add_lagged_products(const unsigned int lane,
                          double            *out,
                          const std::size_t  n_out) const
      {
        add_lagged_products(x[lane], &y[lane], out, n_out);
        if (!z[lane].empty())
          add_lagged_products(z[lane], nullptr, out, n_out);
      }

      /// Velocity series of the walkers of the current group (one per lane;
      /// z empty in 2D).
      std::vector<std::vector<double>> x, y, z;

    private:
      /// Adds the real part of the autocorrelation of a + i b (b = 0 if null),
      /// zero-padded so the circular correlation equals the linear one for
      /// every lag kept.
      void
      add_lagged_products(const std::vector<double> &a,
                          const std::vector<double> *b,
                          double                    *out,
                          const std::size_t          n_out) const
      {
        const std::size_t n = a.size();
        for (std::size_t i = 0; i < n; ++i)
        {
          buffer[i][0] = a[i];
          buffer[i][1] = b ? (*b)[i] : 0.0;
        }
        for (std::size_t i = n; i < length; ++i)
          buffer[i][0] = buffer[i][1] = 0.0;
        fftw_execute(forward);
        for (std::size_t i = 0; i < length; ++i)
        {
          buffer[i][0] = buffer[i][0] * buffer[i][0] + buffer[i][1] * buffer[i][1];
          buffer[i][1] = 0.0;
        }
        fftw_execute(backward);
        const double scale = 1.0 / static_cast<double>(length);
        for (std::size_t l = 0; l < n_out; ++l)
          out[l] += buffer[l][0] * scale;
      }

      std::size_t   length;
      fftw_complex *buffer;
      fftw_plan     forward, backward;
    };

    /// Smallest 2^a 3^b 5^c 7^d >= n (FFTW is fast on these).
    std::size_t
    fft_friendly_length(const std::size_t n)
    {
      for (std::size_t m = std::max<std::size_t>(n, 1);; ++m)
      {
        std::size_t r = m;
        for (const std::size_t f : {2, 3, 5, 7})
          while (r % f == 0)
            r /= f;
        if (r == 1)
          return m;
      }
    }

    struct Progress
    {
      std::atomic<std::uint64_t> done{0};
      std::uint64_t              total = 1;
    };

    /// The histogram bin of (V_x, V_y), or -1 if outside [-L, L]^2 (in 3D the
    /// histogram is the marginal density of (V_x, V_y)).
    std::int64_t
    histogram_bin(const Plan &plan, const double vx, const double vy)
    {
      const double L = plan.histogram_half_width, scale = plan.n_bins / (2.0 * L);
      const double fx = (vx + L) * scale, fy = (vy + L) * scale;
      if (fx >= 0.0 && fx < plan.n_bins && fy >= 0.0 && fy < plan.n_bins)
        return static_cast<std::int64_t>(static_cast<std::size_t>(fx) * plan.n_bins +
                                         static_cast<std::size_t>(fy));
      return -1;
    }

    /// Sample \p i of a walker at velocity \p V: its series (lane \p k of
    /// \p ws) and its own sums (\p local). The histogram is the caller's
    /// (histogram_bin()). The jump moments exist in 2D only.
    template <int dim>
    void
    record_sample(const kernels::KramersMoyalCoefficients<dim> *moments,
                  const Vec<dim>                               &V,
                  const std::uint64_t                           i,
                  Workspace                                    &ws,
                  const unsigned int                            k,
                  internal::BatchSums                          &local)
    {
      ws.x[k][i] = V[0];
      ws.y[k][i] = V[1];
      if constexpr (dim == 3)
        ws.z[k][i] = V[2];
      const double v2 = norm2<dim>(V);
      for (int a = 0; a < dim; ++a)
      {
        local.s1[a] += V[a];
        local.s3[a] += v2 * V[a];
      }
      // s2: xx, xy, yy, then xz, yz, zz.
      local.s2[0] += V[0] * V[0];
      local.s2[1] += V[0] * V[1];
      local.s2[2] += V[1] * V[1];
      if constexpr (dim == 3)
      {
        local.s2[3] += V[0] * V[2];
        local.s2[4] += V[1] * V[2];
        local.s2[5] += V[2] * V[2];
      }
      local.s4 += v2 * v2;
      if (moments)
      {
        const kernels::JumpMoments<dim> j        = (*moments)(V);
        double                          v_dot_D1 = V[0] * j.D1[0] + V[1] * j.D1[1];
        double                          trace_D2 = j.D2[0][0] + j.D2[1][1];
        if constexpr (dim == 3)
        {
          v_dot_D1 += V[2] * j.D1[2];
          trace_D2 += j.D2[2][2];
        }
        local.v_dot_D1 += v_dot_D1;
        local.trace_D2 += trace_D2;
        local.rate += j.rate;
      }
    }

    /// Walkers [first, first + n) from their initial conditions to the end of the
    /// measurement, interleaved; their contributions are added to \p sums in
    /// walker order.
    template <class Rng, int dim>
    void
    run_group(const Model<dim>                             &m,
              const Plan                                   &plan,
              const kernels::KramersMoyalCoefficients<dim> *moments,
              const std::uint64_t                           seed,
              const std::uint64_t                           first,
              const unsigned int                            n,
              Workspace                                    &ws,
              internal::BatchSums                          &sums,
              Progress                                     &progress)
    {
      std::array<std::optional<Walker<Rng, dim>>, n_lanes> storage;
      Walker<Rng, dim>                                    *lanes[n_lanes] = {};
      for (unsigned int k = 0; k < n; ++k)
      {
        lanes[k]            = &storage[k].emplace(seed, first + k);
        Walker<Rng, dim> &w = *lanes[k];
        for (int i = 0; i < dim; ++i) // in component order
          w.V[i] = m.initial_mean[i] + m.initial_deviation * w.rng.normal();
      }

      for (std::uint64_t i = 0; i < plan.n_burn_in_chunks; ++i)
        advance_lanes(m, lanes, n, plan.burn_in_chunk, false);
      progress.done.fetch_add(n * plan.n_burn_in_chunks, std::memory_order_relaxed);

      std::uint64_t reported = 0;
      for (std::uint64_t i = 0; i < plan.n_samples; ++i)
      {
        for (unsigned int k = 0; k < n; ++k)
        {
          // Counts are integers held exactly in doubles: their order is immaterial.
          record_sample<dim>(moments, lanes[k]->V, i, ws, k, lanes[k]->sums);
          const std::int64_t bin = histogram_bin(plan, lanes[k]->V[0], lanes[k]->V[1]);
          if (bin >= 0)
            sums.histogram[bin] += 1.0;
          else
            sums.outside += 1.0;
        }
        advance_lanes(m, lanes, n, plan.sample_interval, true);
        if ((i & 1023) == 1023)
        {
          progress.done.fetch_add(1024 * n, std::memory_order_relaxed);
          reported += 1024;
        }
      }
      progress.done.fetch_add(n * (plan.n_samples - reported),
                              std::memory_order_relaxed);

      for (unsigned int k = 0; k < n; ++k) // walker order: reproducible sums
      {
        Walker<Rng, dim>    &w     = *lanes[k];
        internal::BatchSums &local = w.sums;
        local.n_walkers            = 1;
        local.n_samples            = static_cast<double>(plan.n_samples);
        local.time                 = plan.n_samples * plan.sample_interval;
        local.measured_collisions  = static_cast<double>(w.n.measured_collisions);
        local.jump_squared         = w.n.jump_squared;
        local.collisions           = w.n.collisions;
        local.candidates           = w.n.candidates;
        local.cap_events           = w.n.cap_events;
        local.violations           = w.n.violations;
        sums.add(local);
        if (!sums.correlation.empty())
          ws.add_lagged_products(k, sums.correlation.data(), sums.correlation.size());
      }
    }

    /// Lanes of the lock-step kernel (lanes.h): 4 doubles fill an AVX2
    /// register, 2 an SSE2 one. Results do not depend on the choice.
    bool
    use_avx2(const Settings &settings)
    {
#if defined(__x86_64__)
      return settings.allow_avx2 && __builtin_cpu_supports("avx2");
#else
      (void)settings;
      return false;
#endif
    }

    unsigned int
    kernel_lanes(const Settings &settings)
    {
      return settings.lanes != 0 ? settings.lanes : use_avx2(settings) ? 4 : 2;
    }

    /// What one walker leaves for its batch: its own sums and lagged products.
    struct WalkerResult
    {
      internal::BatchSums local;
      std::vector<double> lagged;
    };

    /// A batch some of whose walkers are still running.
    /// A batch some of whose walkers are still running, on any thread. Each
    /// walker's result has its own slot; its histogram counts (integers, exact
    /// in any order) are added when it is done, under the mutex; whoever
    /// finishes the batch's last walker sums it in walker order.
    struct PendingBatch
    {
      std::size_t               index;
      std::uint64_t             begin, end;
      std::vector<WalkerResult> results;
      std::mutex                mutex;
      std::vector<double>       histogram;   ///< guarded by mutex
      double                    outside = 0; ///< guarded by mutex
      std::uint64_t             n_done  = 0; ///< guarded by mutex
    };

    /// The batches of a run: those an interrupted run completed (never run
    /// again) and those completed now, guarded for the checkpoints the
    /// controlling thread takes while the workers run.
    class BatchStore
    {
    public:
      /// \p skipped: the batches not to run here (those resumed and, in a
      /// run shared among processes, the other parts'); \p resumed: those
      /// complete from the start.
      BatchStore(std::vector<internal::BatchSums> &batch_sums,
                 const std::vector<char>          &skipped,
                 const std::vector<char>          &resumed_batches)
          : batches(batch_sums), resumed(skipped), done(resumed_batches)
      {
      }
      /// Whether batch b is not run here (fixed during a run).
      bool
      resumed_batch(const std::size_t b) const
      {
        return resumed[b] != 0;
      }
      void
      put(const std::size_t b, internal::BatchSums &&sums)
      {
        std::lock_guard<std::mutex> lock(mutex);
        batches[b] = std::move(sums);
        done[b]    = 1;
      }
      std::vector<char>
      completed() const
      {
        std::lock_guard<std::mutex> lock(mutex);
        return done;
      }
      /// The completed batches as a checkpoint state.
      nlohmann::json
      state() const
      {
        std::lock_guard<std::mutex> lock(mutex);
        nlohmann::json              j = nlohmann::json::object();
        for (std::size_t b = 0; b < batches.size(); ++b)
          if (done[b])
            j[std::to_string(b)] = internal::batch_to_json(batches[b]);
        return j;
      }

    private:
      std::vector<internal::BatchSums> &batches;
      const std::vector<char>          &resumed;
      std::vector<char>                 done;
      mutable std::mutex                mutex;
    };

    /// The work of the lock-step engine, shared by its threads: walkers are
    /// claimed one at a time (threads finish within a walker of each other).
    class SharedWork
    {
    public:
      SharedWork(const Settings   &settings,
                 const Plan       &plan,
                 const std::size_t batch_count,
                 const BatchStore &batch_store)
          : n_walkers(settings.n_walkers), n_batches(batch_count), n_bins(plan.n_bins),
            store(batch_store), pending(batch_count)
      {
      }

      /// The next walker (none of a batch resumed from a checkpoint), or
      /// n_walkers if none is left or the run is interrupted.
      std::uint64_t
      claim()
      {
        while (true)
        {
          if (interrupt_requested())
          {
            stop();
            return n_walkers;
          }
          const std::uint64_t w = next.fetch_add(1, std::memory_order_relaxed);
          if (w >= n_walkers)
            return n_walkers;
          if (!store.resumed_batch(index_of(w)))
            return w;
        }
      }

      std::uint64_t
      begin(const std::size_t b) const
      {
        return b * n_walkers / n_batches;
      }

      /// The index of walker w's batch.
      std::size_t
      index_of(const std::uint64_t w) const
      {
        std::size_t b = static_cast<std::size_t>(w * n_batches / n_walkers);
        while (b + 1 < n_batches && begin(b + 1) <= w)
          ++b;
        while (begin(b) > w)
          --b;
        return b;
      }

      /// The batch of walker w, created on first use.
      PendingBatch &
      batch_of(const std::uint64_t w)
      {
        const std::size_t           b = index_of(w);
        std::lock_guard<std::mutex> lock(mutex);
        if (!pending[b])
        {
          auto p   = std::make_unique<PendingBatch>();
          p->index = b;
          p->begin = begin(b);
          p->end   = begin(b + 1);
          p->results.resize(p->end - p->begin);
          p->histogram.assign(static_cast<std::size_t>(n_bins) * n_bins, 0.0);
          pending[b] = std::move(p);
        }
        return *pending[b];
      }

      /// No walker is handed out any more (after a failure).
      void
      stop()
      {
        next.store(n_walkers, std::memory_order_relaxed);
      }

      void
      release(const std::size_t b)
      {
        std::lock_guard<std::mutex> lock(mutex);
        pending[b].reset();
      }

    private:
      std::uint64_t                              n_walkers;
      std::size_t                                n_batches;
      unsigned int                               n_bins;
      const BatchStore                          &store;
      std::atomic<std::uint64_t>                 next{0};
      std::mutex                                 mutex;
      std::vector<std::unique_ptr<PendingBatch>> pending;
    };

    /// One thread of the lock-step engine (gas on): lanes take walkers from the
    /// batches this thread claims, in walker order; a batch is summed, in walker
    /// order, once its last walker is done, so the result does not depend on
    /// which lane or thread ran what.
    template <class Blocks, unsigned int n_kernel_lanes, int dim> class LaneRunner
    {
    public:
      LaneRunner(const Model<dim>                             &model,
                 const Plan                                   &run_plan,
                 const kernels::KramersMoyalCoefficients<dim> *jump_moments,
                 const Settings                               &run_settings,
                 BatchStore                                   &batch_sums,
                 SharedWork                                   &shared_work,
                 Progress                                     &progress_line)
          : m(model), plan(run_plan), moments(jump_moments), settings(run_settings),
            batches(batch_sums), work(shared_work), progress(progress_line),
            lanes(run_settings.seed),
            ws(run_plan.n_samples, run_plan.fft_length, dim, n_kernel_lanes)
      {
      }

      void
      run()
      {
        unsigned int n_live = 0;
        for (unsigned int k = 0; k < n_kernel_lanes; ++k)
          n_live += take_walker(k);
        if (m.bath)
          loop<true>(n_live);
        else
          loop<false>(n_live);
      }

    private:
      template <bool Bath>
      void
      loop(unsigned int n_live)
      {
#if defined(__x86_64__)
        if (use_avx2(settings))
          return loop_avx2<Bath>(n_live);
#endif
        loop_generic<Bath>(n_live);
      }

      // The same loop compiled twice; neither uses FMA, so both round alike.
#if defined(__x86_64__)
      template <bool Bath>
      [[gnu::target("avx2"), gnu::noinline]] void
      loop_avx2(unsigned int n_live)
      {
        loop_body<Bath>(n_live);
      }
#endif
      template <bool Bath>
      [[gnu::noinline]] void
      loop_generic(unsigned int n_live)
      {
        loop_body<Bath>(n_live);
      }

      template <bool Bath>
      [[gnu::always_inline]] inline void
      loop_body(unsigned int n_live)
      {
        while (n_live > 0)
        {
          lanes.template event<Bath>(m);
          for (unsigned int k = 0; k < n_kernel_lanes; ++k)
            if (lanes.segment_over[k] != 0 && lanes.live[k])
              n_live -= end_segment(k);
        }
      }

      /// Give lane k the next walker. False if there is none (the lane stops).
      [[gnu::noinline]] bool
      take_walker(const unsigned int k)
      {
        const std::uint64_t next_walker = work.claim();
        if (next_walker == settings.n_walkers)
        {
          lanes.stop(k);
          return false;
        }
        batch_of[k] = &work.batch_of(next_walker);
        lanes.start(k, next_walker);
        local[k]                   = internal::BatchSums();
        segment[k]                 = 0;
        CounterStream<Blocks> &aux = lanes.auxiliary(k);
        for (int i = 0; i < dim; ++i) // in component order
          lanes.V[i][k] = m.initial_mean[i] + m.initial_deviation * aux.normal();
        begin_segment(k);
        return true;
      }

      void
      begin_segment(const unsigned int k)
      {
        const std::uint64_t s = segment[k];
        if (s < plan.n_burn_in_chunks)
        {
          lanes.remaining[k] = plan.burn_in_chunk;
          lanes.measuring[k] = 0.0;
          return;
        }
        // The histogram bin is taken from the series when the walker is done.
        Vec<dim> V;
        for (int i = 0; i < dim; ++i)
          V[i] = lanes.V[i][k];
        record_sample<dim>(moments, V, s - plan.n_burn_in_chunks, ws, k, local[k]);
        lanes.remaining[k] = plan.sample_interval;
        lanes.measuring[k] = 1.0;
      }

      /// Lane k reached the end of a segment. Returns 1 if the lane stopped.
      [[gnu::noinline]] unsigned int
      end_segment(const unsigned int k)
      {
        if (++segment[k] < plan.n_burn_in_chunks + plan.n_samples)
        {
          if ((segment[k] & 1023) == 0) // the progress line moves within walkers
          {
            progress.done.fetch_add(1024, std::memory_order_relaxed);
            if (interrupt_requested()) // the walker's batch stays incomplete
            {
              lanes.stop(k);
              return 1;
            }
          }
          begin_segment(k);
          return 0;
        }
        finish_walker(k);
        return take_walker(k) ? 0 : 1;
      }

      void
      finish_walker(const unsigned int k)
      {
        PendingBatch        &p = *batch_of[k];
        WalkerResult        &r = p.results[lanes.walker[k] - p.begin];
        internal::BatchSums &l = local[k];
        l.n_walkers            = 1;
        l.n_samples            = static_cast<double>(plan.n_samples);
        l.time                 = plan.n_samples * plan.sample_interval;
        l.measured_collisions  = lanes.measured_collisions[k];
        l.jump_squared         = lanes.jump_squared[k];
        l.collisions           = static_cast<std::uint64_t>(lanes.collisions[k]);
        l.candidates           = static_cast<std::uint64_t>(lanes.candidates[k]);
        l.cap_events           = static_cast<std::uint64_t>(lanes.cap_events[k]);
        l.violations           = static_cast<std::uint64_t>(lanes.violations[k]);
        r.local                = l;
        r.lagged.assign(plan.n_lags + 1, 0.0);
        ws.add_lagged_products(k, r.lagged.data(), r.lagged.size());
        const std::uint64_t n_segments = plan.n_burn_in_chunks + plan.n_samples;
        progress.done.fetch_add(n_segments - 1024 * ((n_segments - 1) / 1024),
                                std::memory_order_relaxed);
        // Histogram counts from the series, in one locked pass per walker (an
        // atomic add per sample made the threads fight over the central bins'
        // cache lines). The last walker's thread sees every other result.
        {
          std::lock_guard<std::mutex> lock(p.mutex);
          for (std::uint64_t i = 0; i < plan.n_samples; ++i)
          {
            const std::int64_t bin = histogram_bin(plan, ws.x[k][i], ws.y[k][i]);
            if (bin >= 0)
              p.histogram[bin] += 1.0;
            else
              p.outside += 1.0;
          }
          if (++p.n_done < p.end - p.begin)
            return;
        }
        internal::BatchSums sums(plan.n_bins, plan.n_lags);
        for (const WalkerResult &w : p.results) // walker order: reproducible sums
        {
          sums.add(w.local);
          for (std::size_t i = 0; i < w.lagged.size(); ++i)
            sums.correlation[i] += w.lagged[i];
        }
        sums.histogram = std::move(p.histogram);
        sums.outside   = p.outside;
        batches.put(p.index, std::move(sums));
        work.release(p.index);
      }

      const Model<dim>                             &m;
      const Plan                                   &plan;
      const kernels::KramersMoyalCoefficients<dim> *moments;
      const Settings                               &settings;
      BatchStore                                   &batches;
      SharedWork                                   &work;
      Progress                                     &progress;
      internal::Lanes<Blocks, n_kernel_lanes, dim>  lanes;
      Workspace                                     ws;

      PendingBatch       *batch_of[n_kernel_lanes] = {};
      internal::BatchSums local[n_kernel_lanes];
      std::uint64_t       segment[n_kernel_lanes] = {};
    };

    /// Cap of the candidate horizon with the bath on: trades the margin it forces
    /// on the bound (wasted candidates) against the horizons that expire without
    /// a candidate. Minimises the expected number of events per unit time, with an
    /// expired horizon costing about half a candidate.
    template <int dim>
    void
    choose_cap(Model<dim> &m, const double typical_c, const double bound_sigmas)
    {
      const CollisionSampler<dim> &s = m.sampler;
      const double                 u_norm =
          dim == 2 ? std::hypot(s.u[0], s.u[1]) : std::sqrt(norm2<dim>(s.u));
      const double lambda0 = s.candidate_rate(typical_c);
      m.u_norm             = u_norm;
      m.bound_sigmas       = bound_sigmas;
      const auto margin    = [&](const double h) { return m.margin_for(h); };
      double     best_h    = 1.0 / lambda0,
             best_cost     = std::numeric_limits<double>::infinity();
      for (double x = 1e-4; x <= 1e3; x *= 1.05)
      {
        const double h      = x / lambda0;
        const double lambda = s.candidate_rate(typical_c + margin(h));
        const double p_exp  = std::exp(-lambda * h);
        const double cost   = lambda * (1.0 + 0.5 * p_exp / (-std::expm1(-lambda * h)));
        if (cost < best_cost)
        {
          best_cost = cost;
          best_h    = h;
        }
      }
      m.cap    = best_h;
      m.margin = margin(best_h);
    }

    /// One thread of the scalar event loop: claims batches in turn (from
    /// \p next_batch), walkers n_lanes at a time with streams of type Rng,
    /// until none is left or an interruption leaves its batch incomplete.
    template <class Rng, int dim>
    void
    run_scalar_batches(const Model<dim>                             &m,
                       const Plan                                   &plan,
                       const kernels::KramersMoyalCoefficients<dim> *moments,
                       const Settings                               &settings,
                       BatchStore                                   &batches,
                       const std::size_t                             nb,
                       std::atomic<std::size_t>                     &next_batch,
                       Progress                                     &progress)
    {
      const std::uint64_t n_walkers = settings.n_walkers;
      Workspace           ws(plan.n_samples, plan.fft_length, dim);
      for (std::size_t b; (b = next_batch.fetch_add(1)) < nb;)
      {
        if (interrupt_requested())
          break;
        if (batches.resumed_batch(b))
          continue;
        internal::BatchSums sums(plan.n_bins, plan.n_lags);
        const std::uint64_t begin = b * n_walkers / nb;
        const std::uint64_t end   = (b + 1) * n_walkers / nb;
        bool                whole = true;
        for (std::uint64_t w = begin; w < end && whole; w += n_lanes)
        {
          const auto n =
              static_cast<unsigned int>(std::min<std::uint64_t>(n_lanes, end - w));
          run_group<Rng, dim>(
              m, plan, moments, settings.seed, w, n, ws, sums, progress);
          whole = !interrupt_requested();
        }
        if (!whole) // interrupted: the batch stays incomplete
          break;
        batches.put(b, std::move(sums));
      }
    }

    /// While workers run (\p running of them, guarded by \p mutex and
    /// signalled by \p finished): the timer checkpoints and the progress
    /// line, once a second.
    void
    watch_workers(const Settings            &settings,
                  BatchStore                &batches,
                  const Progress            &progress,
                  const std::size_t          nb,
                  std::atomic<unsigned int> &running,
                  std::mutex                &mutex,
                  std::condition_variable   &finished)
    {
      const Stopwatch              stopwatch;
      const bool                   tty             = isatty(fileno(stderr));
      double                       last_print      = 0.0;
      double                       last_checkpoint = 0.0;
      std::unique_lock<std::mutex> lock(mutex);
      while (running > 0)
      {
        finished.wait_for(lock, std::chrono::seconds(1));
        const double elapsed = stopwatch.seconds();
        if (settings.checkpoint && settings.checkpoint_interval_s > 0 && running > 0 &&
            elapsed - last_checkpoint >= settings.checkpoint_interval_s)
        {
          last_checkpoint = elapsed;
          lock.unlock();
          settings.checkpoint(batches.state());
          lock.lock();
        }
        if (!settings.progress || running == 0 ||
            elapsed - last_print < (tty ? 0.9 : 4.9))
          continue;
        last_print             = elapsed;
        const auto n_completed = [](const BatchStore &store)
        {
          const auto done = store.completed();
          return static_cast<std::size_t>(std::count(done.begin(), done.end(), 1));
        };
        const double fraction = static_cast<double>(progress.done.load()) /
                                static_cast<double>(progress.total);
        const double left = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
        std::fprintf(stderr,
                     "%s[monte carlo] %.0f s elapsed, %5.1f%% done (%zu of %zu "
                     "batches), ~%.0f s left%s",
                     tty ? "\r" : "",
                     elapsed,
                     100.0 * fraction,
                     n_completed(batches),
                     nb,
                     left,
                     tty ? "   " : "\n");
        std::fflush(stderr);
      }
    }

    /// Runs the batches on \p n_threads threads. With a counter-based generator
    /// (Blocks) and the gas on, each thread runs the lock-step engine; otherwise
    /// (bath only, or the mt19937 baseline) walkers go n_lanes at a time through
    /// the scalar event loop with streams of type Rng.
    template <class Rng, class Blocks, int dim>
    void
    run_batches(const Model<dim>                             &m,
                const Plan                                   &plan,
                const kernels::KramersMoyalCoefficients<dim> *moments,
                const Settings                               &settings,
                BatchStore                                   &batches,
                const std::size_t                             nb,
                const unsigned int                            n_threads,
                Progress                                     &progress)
    {
      std::atomic<std::size_t>  next_batch{0};                     // scalar engine
      SharedWork                work(settings, plan, nb, batches); // lock-step
      std::atomic<unsigned int> running{n_threads};
      std::mutex                mutex;
      std::condition_variable   finished;
      std::exception_ptr        failure;

      const auto worker = [&]()
      {
        try
        {
          bool lock_step = false;
          if constexpr (!std::is_void_v<Blocks>)
            if (m.gas)
            {
              lock_step = true;
              if (kernel_lanes(settings) == 4)
                std::make_unique<LaneRunner<Blocks, 4, dim>>(
                    m, plan, moments, settings, batches, work, progress)
                    ->run();
              else
                std::make_unique<LaneRunner<Blocks, 2, dim>>(
                    m, plan, moments, settings, batches, work, progress)
                    ->run();
            }
          if (!lock_step)
            run_scalar_batches<Rng, dim>(
                m, plan, moments, settings, batches, nb, next_batch, progress);
        }
        catch (...)
        {
          std::lock_guard<std::mutex> lock(mutex);
          if (!failure)
            failure = std::current_exception();
          next_batch = nb; // stop the others early
          work.stop();
        }
        {
          std::lock_guard<std::mutex> lock(mutex);
          --running;
        }
        finished.notify_all();
      };

      std::vector<std::thread> threads;
      for (unsigned int t = 0; t < n_threads; ++t)
        threads.emplace_back(worker);
      watch_workers(settings, batches, progress, nb, running, mutex, finished);
      for (auto &t : threads)
        t.join();
      if (settings.progress && isatty(fileno(stderr)))
        std::fprintf(stderr, "\n");
      if (failure)
        std::rethrow_exception(failure);
    }
  } // namespace

  namespace
  {
    [[noreturn]] void
    fail(const std::string &what)
    {
      throw std::invalid_argument("run_monte_carlo: " + what);
    }

    /// The consistency checks of run_monte_carlo's arguments.
    void
    check_arguments(const kernels::PhysicalParameters &p,
                    const bool                         bath,
                    const bool                         gas,
                    const Settings                    &settings)
    {
      if (!bath && !gas)
        fail("at least one of the bath and the gas collisions must act");
      if (p.dimension != 2 && p.dimension != 3)
        fail("the dimension must be 2 or 3 (got " + std::to_string(p.dimension) + ")");
      if (!(p.intruder_mass > 0) || !(p.gas_mass > 0))
        fail("masses must be positive");
      if (bath && !(p.bath_drag > 0 && p.bath_temperature > 0))
        fail("the bath needs a positive drag and temperature");
      if (settings.n_batches < 20)
        fail("n_batches must be >= 20 for meaningful error bars (got " +
             std::to_string(settings.n_batches) + ")");
      if (settings.n_walkers < settings.n_batches)
        fail("n_walkers (" + std::to_string(settings.n_walkers) +
             ") must be at least n_batches (" + std::to_string(settings.n_batches) +
             ")");
      if (!(settings.burn_in_relaxation_times >= 0))
        fail("burn_in_relaxation_times must be >= 0");
      if (!(settings.sample_interval >= 0) || !(settings.max_lag >= 0) ||
          !(settings.measurement_time >= 0) || !(settings.histogram_half_width >= 0))
        fail("times and the histogram half width must be >= 0 (0 = automatic)");
      if (settings.n_histogram_bins < 1)
        fail("n_histogram_bins must be >= 1");
      if (settings.lanes != 0 && settings.lanes != 2 && settings.lanes != 4)
        fail("lanes must be 0 (automatic), 2 or 4 (got " +
             std::to_string(settings.lanes) + ")");
      if (!(settings.bound_sigmas >= 0))
        fail("bound_sigmas must be >= 0");
      if (!(settings.correlation_cutoff_relaxation_times > 0))
        fail("correlation_cutoff_relaxation_times must be > 0");
    }

    /// The engine that runs: 'automatic' resolved by the CPU.
    RandomEngine
    resolve_engine(const RandomEngine requested)
    {
      RandomEngine engine = requested;
      if (engine == RandomEngine::automatic)
        engine = cpu_has_aes_ni() ? RandomEngine::ars : RandomEngine::philox;
      if (engine == RandomEngine::ars && !cpu_has_aes_ni())
        fail("the ars random engine needs a CPU with AES-NI (use philox)");
      return engine;
    }

    /// The run's time unit (time_unit() in monte_carlo.h): the Langevin
    /// relaxation time M/Gamma, or the longest mean time between collisions,
    /// 1/r(u) (r grows with |V - u|), with the bath's rate added, where the
    /// gas would relax the intruder faster than its collisions come. For an
    /// intruder lighter than the grains M/Gamma is shorter than the time
    /// between collisions: at M = 0.106, phi = 1e-6 and no bath, a burn-in of
    /// 20 M/Gamma held 2.7 collisions per walker, and T_tr came out 5.7
    /// standard errors above the exact Maxwellian; at M = 0.5 a D_tr cutoff
    /// of 5 M/Gamma left D_tr 2 standard errors high (docs/monte_carlo.md,
    /// "The time unit").
    double
    unit_of_time(const kernels::PhysicalParameters &p,
                 const kernels::GasState           &gs,
                 const kernels::LangevinTheory     &theory,
                 const bool                         gas)
    {
      const double tau = theory.relaxation_time();
      if (!gas)
        return tau;
      // At V = u, r = c_d chi E|w|: the candidate rate of the bound B = 0.
      const double r_min =
          p.dimension == 2 ? kernels::KramersMoyalCoefficients<2>(p, gs).collision_rate(
                                 p.gas_mean<2>())
                           : CollisionSampler<3>(p, gs).candidate_rate(0.0);
      if (!(r_min > 0))
        return tau;
      // The bath relaxes at gamma_b/M whatever the collisions do; the gas at
      // gamma_g/M, but no faster than the collisions come (a light intruder:
      // gamma_g/M above r). The bath alone must not wait for collisions
      // that do not matter (M = 0.23, gamma_b = 1.5e3, phi = 1e-6: 1/r = 1.7e3
      // against M/gamma_b = 1.5e-4; docs/monte_carlo.md, "Burn-in").
      const double M = theory.intruder_mass;
      if (theory.gamma_g / M <= r_min)
        return tau; // M/Gamma, as computed everywhere else
      return 1.0 / (theory.gamma_b / M + r_min);
    }

    /// Sampling, burn-in, lags and histogram of the run, in physical units.
    Plan
    make_plan(const kernels::PhysicalParameters &p,
              const kernels::LangevinTheory     &theory,
              const Settings                    &settings,
              const double                       tau)
    {
      Plan plan{};
      plan.sample_interval =
          settings.sample_interval > 0 ? settings.sample_interval : 0.25 * tau;
      const double measurement = settings.measurement_time > 0
                                     ? settings.measurement_time
                                     : settings.measurement_relaxation_times * tau;
      if (!(measurement > 0))
        fail("the measurement time must be positive");
      plan.n_samples = std::max<std::uint64_t>(
          1,
          static_cast<std::uint64_t>(std::llround(measurement / plan.sample_interval)));
      const double max_lag = settings.max_lag > 0 ? settings.max_lag : 8.0 * tau;
      plan.n_lags          = static_cast<unsigned int>(
          std::min<double>(static_cast<double>(plan.n_samples - 1),
                           std::llround(max_lag / plan.sample_interval)));
      plan.burn_in_time = settings.burn_in_relaxation_times * tau;
      plan.n_burn_in_chunks =
          plan.burn_in_time > 0
              ? std::max<std::uint64_t>(
                    1, std::ceil(plan.burn_in_time / plan.sample_interval))
              : 0;
      plan.burn_in_chunk =
          plan.n_burn_in_chunks > 0 ? plan.burn_in_time / plan.n_burn_in_chunks : 0.0;
      plan.n_bins      = settings.n_histogram_bins;
      double mean_norm = std::hypot(theory.mean_velocity[0], theory.mean_velocity[1]);
      if (p.dimension == 3)
        mean_norm = std::hypot(mean_norm, theory.mean_velocity[2]);
      plan.histogram_half_width =
          settings.histogram_half_width > 0
              ? settings.histogram_half_width
              : 5.0 * std::sqrt(theory.T_tr / p.intruder_mass) + mean_norm;
      plan.fft_length = fft_friendly_length(plan.n_samples + plan.n_lags);

      return plan;
    }

    /// The walkers' dynamics: sampler, bath transition, start, candidate bound.
    template <int dim>
    Model<dim>
    make_model(const kernels::PhysicalParameters &p,
               const kernels::GasState           &gs,
               const kernels::LangevinTheory     &theory,
               const bool                         bath,
               const bool                         gas,
               const Settings                    &settings)
    {
      Model<dim> m;
      m.bath    = bath;
      m.gas     = gas;
      m.sampler = CollisionSampler<dim>(p, gs);
      m.ou      = BathTransition(p);
      for (int i = 0; i < dim; ++i)
        m.initial_mean[i] = theory.mean_velocity[i];
      m.initial_deviation = std::sqrt(theory.T_tr / p.intruder_mass);
      if (bath && gas)
      {
        // The typical |V - u|^2: |<V> - u|^2 + d T_tr/M.
        double du2 = 0.0;
        for (int i = 0; i < dim; ++i)
        {
          const double du = theory.mean_velocity[i] - p.gas_mean_velocity[i];
          du2             = du2 + du * du;
        }
        choose_cap(m,
                   std::sqrt(du2 + double(dim) * theory.T_tr / p.intruder_mass),
                   settings.bound_sigmas);
      }

      return m;
    }

    /// Run every batch with the stream type of \p engine.
    template <int dim>
    void
    run_engine(const RandomEngine                            engine,
               const Model<dim>                             &m,
               const Plan                                   &plan,
               const kernels::KramersMoyalCoefficients<dim> *moments,
               const Settings                               &settings,
               BatchStore                                   &batches,
               const std::size_t                             nb,
               const unsigned int                            n_threads,
               Progress                                     &progress)
    {
      switch (engine)
      {
#if R123_USE_AES_NI
      case RandomEngine::ars:
        run_batches<ArsStream, ArsBlocks, dim>(
            m, plan, moments, settings, batches, nb, n_threads, progress);
        break;
#endif
      case RandomEngine::mt19937:
        run_batches<MersenneStream, void, dim>(
            m, plan, moments, settings, batches, nb, n_threads, progress);
        break;
      default:
        run_batches<PhiloxStream, PhiloxBlocks, dim>(
            m, plan, moments, settings, batches, nb, n_threads, progress);
      }
    }
  } // namespace

  namespace
  {
    unsigned int
    resolve_threads(const Settings &settings)
    {
      const unsigned int n = settings.n_threads > 0
                                 ? settings.n_threads
                                 : std::max(1u, std::thread::hardware_concurrency());
      return std::min<unsigned int>(n, settings.n_batches);
    }

    double
    estimate_bytes(const Plan        &plan,
                   const Settings    &settings,
                   const unsigned int dimension,
                   std::string       *what)
    {
      const double n_threads = resolve_threads(settings);
      const double lanes     = 4;
      const double per_thread =
          lanes * (dimension * 8.0 * plan.n_samples + 2.0 * 16 * plan.fft_length);
      const double walkers_per_batch =
          std::ceil(static_cast<double>(settings.n_walkers) / settings.n_batches);
      const double per_walker =
          sizeof(internal::BatchSums) + 8.0 * (plan.n_lags + 1) + 64;
      const double pending = (n_threads + 1) * walkers_per_batch * per_walker;
      const double per_batch =
          (8.0 + 40.0) * (double(plan.n_bins) * plan.n_bins + plan.n_lags + 1);
      const double bytes =
          n_threads * per_thread + pending + settings.n_batches * per_batch;
      if (what != nullptr)
      {
        char text[320];
        std::snprintf(text,
                      sizeof text,
                      "%.3g GB (%.0f threads x %.3g MB of velocity series and FFT "
                      "buffers for %llu samples; %.3g walkers per batch in progress x "
                      "%.0f bytes; %u batches x %.3g MB of histogram and C(t))",
                      bytes / 1e9,
                      n_threads,
                      per_thread / 1e6,
                      static_cast<unsigned long long>(plan.n_samples),
                      walkers_per_batch,
                      per_walker,
                      settings.n_batches,
                      per_batch / 1e6);
        *what = text;
      }
      return bytes;
    }
  } // namespace

  double
  time_unit(const kernels::PhysicalParameters &p, const bool bath, const bool gas)
  {
    const kernels::GasState gs = kernels::gas_state(p);
    return unit_of_time(p, gs, kernels::langevin_theory(p, gs, bath, gas), gas);
  }

  double
  memory_estimate(const kernels::PhysicalParameters &p,
                  const bool                         bath,
                  const bool                         gas,
                  const Settings                    &settings,
                  std::string                       *what)
  {
    check_arguments(p, bath, gas, settings);
    const kernels::GasState       gs     = kernels::gas_state(p);
    const kernels::LangevinTheory theory = kernels::langevin_theory(p, gs, bath, gas);
    return estimate_bytes(
        make_plan(p, theory, settings, unit_of_time(p, gs, theory, gas)),
        settings,
        p.dimension,
        what);
  }

  namespace
  {
    /// The batches an interrupted run completed (Settings::resume_batches),
    /// put into \p batches; the flags say which.
    std::vector<char>
    resume_batches(const Settings &settings, std::vector<internal::BatchSums> &batches)
    {
      std::vector<char> resumed(settings.n_batches, 0);
      if (settings.resume_batches.is_object())
        for (auto it = settings.resume_batches.begin();
             it != settings.resume_batches.end();
             ++it)
        {
          const std::size_t b = std::stoul(it.key());
          if (b >= batches.size())
            fail("resume_batches names batch " + it.key() + " of a run with " +
                 std::to_string(batches.size()) + " batches");
          batches[b] = internal::batch_from_json(it.value());
          resumed[b] = 1;
        }
      return resumed;
    }

    /// The batches this process does not run: the resumed ones and, when
    /// the run is shared, the other parts'.
    std::vector<char>
    skipped_batches(const Settings &settings, const std::vector<char> &resumed)
    {
      if (settings.n_parts == 0 || settings.part >= settings.n_parts ||
          (settings.n_parts > 1 && !settings.exchange))
        fail("part " + std::to_string(settings.part) + " of " +
             std::to_string(settings.n_parts) + " parts (with an exchange)");
      std::vector<char> skipped = resumed;
      for (std::size_t b = 0; b < skipped.size(); ++b)
        if (b % settings.n_parts != settings.part)
          skipped[b] = 1;
      return skipped;
    }

    /// After the run: the completed batches (all of them unless interrupted)
    /// of every part when the run is shared, the others dropped.
    void
    gather_completed(const Settings                   &settings,
                     const BatchStore                 &store,
                     std::vector<internal::BatchSums> &batches,
                     Result                           &r)
    {
      std::vector<char> completed = store.completed();
      r.batches_state             = store.state();
      if (settings.n_parts > 1)
      {
        r.batches_state = settings.exchange(r.batches_state);
        std::fill(completed.begin(), completed.end(), 0);
        for (auto it = r.batches_state.begin(); it != r.batches_state.end(); ++it)
        {
          const std::size_t b = std::stoul(it.key());
          batches[b]          = internal::batch_from_json(it.value());
          completed[b]        = 1;
        }
      }
      r.n_batches_done =
          static_cast<unsigned int>(std::count(completed.begin(), completed.end(), 1));
      r.complete = r.n_batches_done == batches.size();
      if (!r.complete)
      {
        std::vector<internal::BatchSums> done;
        for (std::size_t b = 0; b < batches.size(); ++b)
          if (completed[b])
            done.push_back(std::move(batches[b]));
        batches = std::move(done);
      }
    }

    /// The estimators of the gathered batches.
    void
    analyse_batches(const kernels::PhysicalParameters      &p,
                    const bool                              bath,
                    const bool                              have_jump_moments,
                    const Plan                             &plan,
                    const Settings                         &settings,
                    const std::vector<internal::BatchSums> &batches,
                    Result                                 &r)
    {
      internal::AnalysisContext ctx{};
      ctx.dimension            = p.dimension;
      ctx.intruder_mass        = p.intruder_mass;
      ctx.bath_rate            = bath ? p.bath_drag / p.intruder_mass : 0.0;
      ctx.bath_temperature     = p.bath_temperature;
      ctx.centred              = r.centred;
      ctx.have_jump_moments    = have_jump_moments;
      ctx.sample_interval      = plan.sample_interval;
      ctx.n_samples_per_walker = plan.n_samples;
      ctx.n_lags               = plan.n_lags;
      ctx.cutoff_time = settings.correlation_cutoff_relaxation_times * r.time_unit;
      if (!batches.empty())
        internal::analyse(batches, ctx, r);
    }
  } // namespace

  Result
  run_monte_carlo(const kernels::PhysicalParameters &p,
                  const bool                         bath,
                  const bool                         gas,
                  const Settings                    &settings)
  {
    check_arguments(p, bath, gas, settings);

    const kernels::GasState       gs     = kernels::gas_state(p);
    const kernels::LangevinTheory theory = kernels::langevin_theory(p, gs, bath, gas);
    const double                  tau    = theory.relaxation_time();

    Result r;
    r.bath                    = bath;
    r.gas                     = gas;
    r.n_walkers               = settings.n_walkers;
    r.seed                    = settings.seed;
    r.n_batches               = settings.n_batches;
    const RandomEngine engine = resolve_engine(settings.random_engine);
    r.random_engine           = engine == RandomEngine::mt19937  ? "mt19937"
                                : engine == RandomEngine::philox ? PhiloxBlocks::name
#if R123_USE_AES_NI
                                                       : ArsBlocks::name;
#else
                                                       : "";
#endif
    r.relaxation_time = tau;
    r.dimension       = p.dimension;
    r.centred         = false;
    for (unsigned int i = 0; i < p.dimension; ++i)
      r.centred = r.centred || (gas && p.gas_mean_velocity[i] != 0.0);

    r.time_unit            = unit_of_time(p, gs, theory, gas);
    const Plan plan        = make_plan(p, theory, settings, r.time_unit);
    r.burn_in_time         = plan.burn_in_time;
    r.sample_interval      = plan.sample_interval;
    r.n_samples            = plan.n_samples;
    r.measurement_time     = plan.n_samples * plan.sample_interval;
    r.histogram_half_width = plan.histogram_half_width;
    r.n_histogram_bins     = plan.n_bins;

    const bool         have_moments = gas && settings.evaluate_jump_moments;
    const unsigned int n_threads    = resolve_threads(settings);
    r.n_threads                     = n_threads;

    std::vector<internal::BatchSums> batches(settings.n_batches);
    const std::vector<char>          resumed = resume_batches(settings, batches);
    const std::vector<char>          skipped = skipped_batches(settings, resumed);
    BatchStore                       store(batches, skipped, resumed);
    Progress                         progress;
    progress.total = settings.n_walkers * (plan.n_burn_in_chunks + plan.n_samples);
    for (std::size_t b = 0; b < batches.size(); ++b)
      if (skipped[b])
        progress.done += ((b + 1) * settings.n_walkers / batches.size() -
                          b * settings.n_walkers / batches.size()) *
                         (plan.n_burn_in_chunks + plan.n_samples);
    const auto run_walkers = [&](const auto &m)
    {
      constexpr int dim = std::decay_t<decltype(m)>::dimension;
      std::optional<kernels::KramersMoyalCoefficients<dim>> km;
      if (have_moments)
        km.emplace(p, gs);
      const kernels::KramersMoyalCoefficients<dim> *moments = km ? &*km : nullptr;
      r.candidate_horizon                                   = m.cap;
      r.bound_margin                                        = m.margin;
      const Stopwatch stopwatch;
      run_engine(engine,
                 m,
                 plan,
                 moments,
                 settings,
                 store,
                 batches.size(),
                 n_threads,
                 progress);
      r.wall_seconds = stopwatch.seconds();
    };
    if (p.dimension == 2)
      run_walkers(make_model<2>(p, gs, theory, bath, gas, settings));
    else
      run_walkers(make_model<3>(p, gs, theory, bath, gas, settings));

    gather_completed(settings, store, batches, r);
    // Without the gas the jump moments vanish identically: the estimators that
    // use them are still defined (bath terms only).
    analyse_batches(p, bath, have_moments || !gas, plan, settings, batches, r);
    r.collisions_per_second = r.collisions / r.wall_seconds;
    return r;
  }
} // namespace granbath::monte_carlo
