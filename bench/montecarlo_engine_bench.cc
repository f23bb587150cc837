// Throughput of the master-equation Monte Carlo: accepted collisions per second
// per core, for 1 and 2 threads (thread scaling), for the production engine
// (lock-step, ARS where the CPU has AES-NI) against a straightforward scalar
// engine on std::mt19937 + std::normal_distribution, in the same run.
//
//   build/bin/bench_montecarlo_engine_bench --benchmark_repetitions=3
//     --benchmark_report_aggregates_only=true
//
// Scenes (all PhysicalParameters{} unless said, M = 100):
//   Engine/<scene>/<engine>/<threads>: run_monte_carlo on 2000 walkers,
//     scene 0 = bath + gas, collision-bound settings (a sample every relaxation
//     time, no jump-moment evaluation): the event loop itself;
//     scene 1 = gas only (no bath), same settings;
//     scene 2 = bath + gas with the default settings (a sample every 0.25
//     relaxation times, jump moments evaluated at every sample, FFT of C(t)).
//   dim = 2 (disks) or 3 (spheres; scene 2 then without the jump moments,
//   which exist in 2D only).
//   engine 0 = automatic (lock-step, ARS-7 with AES-NI, else Philox), 1 = mt19937
//   + std::normal_distribution (scalar engine), 2 = Philox4x64-10 (lock-step),
//   3 = automatic without AVX2 (the SSE2 event loop, 2 lanes: what a CPU
//   without AVX2 runs).
// Micro benchmarks: one candidate collision, and the random variates.
// collisions_per_cpu_s divides by the process CPU time of all threads: on a
// machine shared with other jobs it still shows whether a second thread costs
// efficiency, which wall-clock scaling then cannot.
#include "monte_carlo/collision.h"
#include "monte_carlo/monte_carlo.h"
#include "monte_carlo/random.h"

#include <kernels/gas.h>
#include <kernels/langevin.h>

#include <benchmark/benchmark.h>

#include <ctime>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  void
  BM_Engine(benchmark::State &state)
  {
    const int          scene   = static_cast<int>(state.range(0));
    const RandomEngine engine  = state.range(1) == 1   ? RandomEngine::mt19937
                                 : state.range(1) == 2 ? RandomEngine::philox
                                                       : RandomEngine::automatic;
    const unsigned int threads = static_cast<unsigned int>(state.range(2));

    kernels::PhysicalParameters p;
    p.dimension = static_cast<unsigned int>(state.range(3));
    Settings s;
    s.n_walkers                    = 2000;
    s.n_batches                    = 40;
    s.n_threads                    = threads;
    s.burn_in_relaxation_times     = 10;
    s.measurement_relaxation_times = 50;
    s.random_engine                = engine;
    s.progress                     = false;
    s.allow_avx2                   = state.range(1) != 3;
    const bool bath                = scene != 1;
    if (scene != 2)
    {
      s.sample_interval = kernels::langevin_theory(p, kernels::gas_state(p), bath, true)
                              .relaxation_time();
      s.evaluate_jump_moments = false;
    }
    if (p.dimension == 3)
      s.evaluate_jump_moments = false;

    double collisions = 0, seconds = 0, candidates = 0, cpu_seconds = 0;
    for (auto _ : state)
    {
      s.seed             = state.iterations() + 1;
      const auto   start = std::clock();
      const Result r     = run_monte_carlo(p, bath, true, s);
      cpu_seconds += static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
      state.SetIterationTime(r.wall_seconds);
      collisions += static_cast<double>(r.collisions);
      candidates += static_cast<double>(r.candidates);
      seconds += r.wall_seconds;
      if (r.bound_violations != 0)
        state.SkipWithError("bound violations");
    }
    state.counters["collisions_per_s"]          = collisions / seconds;
    state.counters["collisions_per_s_per_core"] = collisions / seconds / threads;
    state.counters["ns_per_candidate_per_core"] = 1e9 * seconds * threads / candidates;
    // Process CPU time (all threads): the per-core efficiency even when other
    // jobs share the machine and wall-clock scaling cannot be measured.
    state.counters["collisions_per_cpu_s"] = collisions / cpu_seconds;
  }
  BENCHMARK(BM_Engine)
      ->ArgNames({"scene", "engine", "threads", "dim"})
      ->ArgsProduct({{0, 1, 2}, {0, 1, 2, 3}, {1, 2}, {2, 3}})
      ->UseManualTime()
      ->Unit(benchmark::kMillisecond)
      ->Iterations(2);

  template <class Rng, int dim>
  void
  BM_Candidate(benchmark::State &state)
  {
    kernels::PhysicalParameters p;
    p.dimension                     = dim;
    const auto                  gas = kernels::gas_state(p);
    const CollisionSampler<dim> sampler(p, gas);
    Rng                         rng(1, 2);
    Vec<dim>                    c{};
    c[0] = 0.05;
    c[1] = -0.03;
    c[dim - 1] += dim == 3 ? 0.02 : 0.0;
    const double B = 0.1;
    Vec<dim>     dV;
    long         accepted = 0;
    for (auto _ : state)
    {
      accepted += sampler.try_collision(c, B, rng, dV);
      benchmark::DoNotOptimize(dV);
    }
    state.counters["acceptance"] = static_cast<double>(accepted) / state.iterations();
  }
  BENCHMARK_TEMPLATE(BM_Candidate, PhiloxStream, 2);
  BENCHMARK_TEMPLATE(BM_Candidate, PhiloxStream, 3);
#if R123_USE_AES_NI
  BENCHMARK_TEMPLATE(BM_Candidate, ArsStream, 2);
  BENCHMARK_TEMPLATE(BM_Candidate, ArsStream, 3);
#endif
  BENCHMARK_TEMPLATE(BM_Candidate, MersenneStream, 2);
  BENCHMARK_TEMPLATE(BM_Candidate, MersenneStream, 3);

  template <class Rng>
  void
  BM_Normal(benchmark::State &state)
  {
    Rng rng(1, 2);
    for (auto _ : state)
      benchmark::DoNotOptimize(rng.normal());
  }
  BENCHMARK_TEMPLATE(BM_Normal, PhiloxStream);
#if R123_USE_AES_NI
  BENCHMARK_TEMPLATE(BM_Normal, ArsStream);
#endif
  BENCHMARK_TEMPLATE(BM_Normal, MersenneStream);

  template <class Rng>
  void
  BM_Exponential(benchmark::State &state)
  {
    Rng rng(1, 2);
    for (auto _ : state)
      benchmark::DoNotOptimize(rng.exponential());
  }
  BENCHMARK_TEMPLATE(BM_Exponential, PhiloxStream);
#if R123_USE_AES_NI
  BENCHMARK_TEMPLATE(BM_Exponential, ArsStream);
#endif
  BENCHMARK_TEMPLATE(BM_Exponential, MersenneStream);

  template <class Rng>
  void
  BM_Bits(benchmark::State &state)
  {
    Rng rng(1, 2);
    for (auto _ : state)
      benchmark::DoNotOptimize(rng.next_bits());
  }
  BENCHMARK_TEMPLATE(BM_Bits, PhiloxStream);
#if R123_USE_AES_NI
  BENCHMARK_TEMPLATE(BM_Bits, ArsStream);
#endif
} // namespace

BENCHMARK_MAIN();
