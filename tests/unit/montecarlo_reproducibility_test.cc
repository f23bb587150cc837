// Counter-based random numbers (Philox or ARS keyed by seed and walker) and a
// fixed reduction order make a run a pure function of (physics, settings, seed):
// the results must be bitwise identical for 1, 2 and 3 threads (which changes
// which lane of the lock-step engine runs which walker, and when), with and
// without the bath, and must change with the seed. The same holds for the
// mt19937 engine (seeded per walker, scalar engine). All of it for d = 2 and
// d = 3, and a run shared among processes (Settings::part, n_parts, exchange, as
// under MPI) must be bitwise that of one process.
#include "monte_carlo/monte_carlo.h"
#include "monte_carlo/random.h"

#include <gtest/gtest.h>

#include <cstring>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  kernels::PhysicalParameters
  parameters(const unsigned int dimension)
  {
    kernels::PhysicalParameters p;
    p.dimension         = dimension;
    p.intruder_mass     = 5.0;
    p.gas_mean_velocity = {{0.1, 0.0, 0.0}}; // exercises the centred estimators too
    return p;
  }

  Settings
  settings(const unsigned int  n_threads,
           const std::uint64_t seed,
           const RandomEngine  engine,
           const unsigned int  lanes,
           const unsigned int  dimension)
  {
    Settings s;
    s.n_walkers                    = 203; // not a multiple of the batch count
    s.n_batches                    = 20;
    s.seed                         = seed;
    s.n_threads                    = n_threads;
    s.burn_in_relaxation_times     = 2;
    s.measurement_relaxation_times = 30;
    s.n_histogram_bins             = 8;
    s.progress                     = false;
    s.random_engine                = engine;
    s.lanes                        = lanes;
    s.evaluate_jump_moments        = dimension == 2; // 2D only
    return s;
  }

  Result
  run(const unsigned int  n_threads,
      const std::uint64_t seed,
      const RandomEngine  engine,
      const bool          bath      = true,
      const unsigned int  lanes     = 0,
      const unsigned int  dimension = 2)
  {
    return run_monte_carlo(parameters(dimension),
                           bath,
                           true,
                           settings(n_threads, seed, engine, lanes, dimension));
  }

  bool
  same_bits(const double a, const double b)
  {
    return std::memcmp(&a, &b, sizeof(double)) == 0;
  }

  void
  expect_identical(const Result &a, const Result &b)
  {
    const auto same = [](const Estimate &x, const Estimate &y)
    { return same_bits(x.value, y.value) && same_bits(x.error, y.error); };
    EXPECT_TRUE(same(a.T_tr, b.T_tr));
    EXPECT_TRUE(same(a.a2, b.a2));
    EXPECT_TRUE(same(a.D_tr, b.D_tr));
    EXPECT_TRUE(same(a.collision_rate, b.collision_rate));
    EXPECT_TRUE(same(a.kernel_collision_rate, b.kernel_collision_rate));
    EXPECT_TRUE(same(a.jump_squared, b.jump_squared));
    EXPECT_TRUE(same(a.initial_decay_rate, b.initial_decay_rate));
    EXPECT_TRUE(same(a.energy_balance, b.energy_balance));
    EXPECT_TRUE(same(a.mean_velocity[0], b.mean_velocity[0]));
    EXPECT_TRUE(same(a.mean_velocity[1], b.mean_velocity[1]));
    EXPECT_EQ(a.dimension, b.dimension);
    if (a.dimension == 3)
    {
      EXPECT_TRUE(same(a.mean_velocity[2], b.mean_velocity[2]));
    }
    EXPECT_EQ(a.collisions, b.collisions);
    EXPECT_EQ(a.candidates, b.candidates);
    EXPECT_EQ(a.cap_events, b.cap_events);
    ASSERT_EQ(a.C.size(), b.C.size());
    for (std::size_t l = 0; l < a.C.size(); ++l)
    {
      EXPECT_TRUE(same_bits(a.C[l], b.C[l])) << l;
      EXPECT_TRUE(same_bits(a.C_error[l], b.C_error[l])) << l;
    }
    ASSERT_EQ(a.histogram.size(), b.histogram.size());
    for (std::size_t c = 0; c < a.histogram.size(); ++c)
    {
      EXPECT_TRUE(same_bits(a.histogram[c], b.histogram[c])) << c;
      EXPECT_TRUE(same_bits(a.histogram_error[c], b.histogram_error[c])) << c;
    }
  }

  void
  check_thread_counts(const RandomEngine engine,
                      const bool         bath,
                      const unsigned int dimension = 2)
  {
    const Result one   = run(1, 42, engine, bath, 0, dimension);
    const Result two   = run(2, 42, engine, bath, 0, dimension);
    const Result three = run(3, 42, engine, bath, 0, dimension);
    EXPECT_EQ(one.n_threads, 1u);
    EXPECT_EQ(two.n_threads, 2u);
    EXPECT_GT(one.collisions, 10000u);
    expect_identical(one, two);
    expect_identical(one, three);
  }
} // namespace

TEST(MonteCarloReproducibility, BitwiseIdenticalForAnyThreadCount)
{
  check_thread_counts(RandomEngine::philox, true);
  check_thread_counts(RandomEngine::philox, false);
}

TEST(MonteCarloReproducibility, ArsEngineIsBitwiseIdenticalForAnyThreadCount)
{
  if (!cpu_has_aes_ni())
    GTEST_SKIP() << "this CPU has no AES-NI";
  check_thread_counts(RandomEngine::ars, true);
  check_thread_counts(RandomEngine::ars, false);
  EXPECT_EQ(run(1, 42, RandomEngine::automatic).random_engine, "ars-7");
}

TEST(MonteCarloReproducibility, BitwiseIdenticalForTwoAndFourLanes)
{
  // The lock-step engine's width (2 lanes: the SSE2 choice, 4: AVX2) changes
  // which walkers advance together; the results must not change.
  for (const bool bath : {true, false})
  {
    const Result two  = run(2, 42, RandomEngine::philox, bath, 2);
    const Result four = run(2, 42, RandomEngine::philox, bath, 4);
    EXPECT_GT(two.collisions, 10000u);
    expect_identical(two, four);
  }
}

TEST(MonteCarloReproducibility, MersenneEngineIsReproducibleToo)
{
  expect_identical(run(1, 42, RandomEngine::mt19937),
                   run(2, 42, RandomEngine::mt19937));
}

TEST(MonteCarloReproducibility, SeedChangesTheRealisation)
{
  const Result a = run(2, 42, RandomEngine::philox);
  const Result b = run(2, 43, RandomEngine::philox);
  const Result c = run(2, 42, RandomEngine::mt19937);
  EXPECT_NE(a.T_tr.value, b.T_tr.value);
  EXPECT_NE(a.collisions, b.collisions);
  EXPECT_NE(a.T_tr.value, c.T_tr.value);
}

TEST(MonteCarloReproducibility, SpheresBitwiseIdenticalForAnyThreadCountAndLanes)
{
  for (const bool bath : {true, false})
  {
    check_thread_counts(RandomEngine::philox, bath, 3);
    if (cpu_has_aes_ni())
      check_thread_counts(RandomEngine::ars, bath, 3);
    const Result two  = run(2, 42, RandomEngine::philox, bath, 2, 3);
    const Result four = run(2, 42, RandomEngine::philox, bath, 4, 3);
    EXPECT_EQ(two.dimension, 3u);
    EXPECT_GT(two.collisions, 10000u);
    expect_identical(two, four);
  }
  expect_identical(run(1, 42, RandomEngine::mt19937, true, 0, 3),
                   run(2, 42, RandomEngine::mt19937, true, 0, 3));
  EXPECT_NE(run(2, 42, RandomEngine::philox, true, 0, 3).T_tr.value,
            run(2, 43, RandomEngine::philox, true, 0, 3).T_tr.value);
}

TEST(MonteCarloReproducibility, SharedAmongPartsIsBitwiseOneProcess)
{
  // Three parts as MPI ranks would run them: parts 1 and 2 first (their
  // exchange keeps their states), then part 0, whose exchange returns the
  // union, as an all-gather would.
  for (const unsigned int dimension : {2u, 3u})
  {
    const auto     p        = parameters(dimension);
    const Settings whole    = settings(2, 42, RandomEngine::philox, 0, dimension);
    nlohmann::json gathered = nlohmann::json::object();
    for (const unsigned int part : {1u, 2u, 0u})
    {
      Settings s = whole;
      s.part     = part;
      s.n_parts  = 3;
      s.exchange = [&](const nlohmann::json &mine)
      {
        for (auto it = mine.begin(); it != mine.end(); ++it)
          gathered[it.key()] = it.value();
        return gathered;
      };
      const Result r = run_monte_carlo(p, true, true, s);
      if (part == 0)
      {
        EXPECT_EQ(gathered.size(), whole.n_batches);
        expect_identical(r, run_monte_carlo(p, true, true, whole));
      }
    }
  }
}
