// The Monte Carlo's interface: bad settings fail with a message naming the
// setting; results are written atomically to summary.json, autocorrelation.csv
// and histogram.csv with the documented fields; the bath bound's violation
// counter works (it counts when the margin is deliberately removed, and stays at
// zero with the default 12 standard deviations).
#include "kernels/interrupt.h"
#include "monte_carlo/monte_carlo.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

using namespace granbath;
using namespace granbath::monte_carlo;

namespace
{
  Settings
  small()
  {
    Settings s;
    s.n_walkers                    = 40;
    s.burn_in_relaxation_times     = 1;
    s.measurement_relaxation_times = 10;
    s.n_histogram_bins             = 4;
    s.progress                     = false;
    return s;
  }

  void
  expect_invalid(const kernels::PhysicalParameters &p,
                 const bool                         bath,
                 const bool                         gas,
                 const Settings                    &s,
                 const std::string                 &needle)
  {
    try
    {
      run_monte_carlo(p, bath, gas, s);
      ADD_FAILURE() << "no exception; expected one mentioning '" << needle << "'";
    }
    catch (const std::invalid_argument &e)
    {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
} // namespace

TEST(MonteCarloInterface, BadSettingsAreRejected)
{
  const kernels::PhysicalParameters p;
  expect_invalid(p, false, false, small(), "at least one");
  Settings s  = small();
  s.n_batches = 10;
  expect_invalid(p, true, true, s, "n_batches");
  s           = small();
  s.n_walkers = 19;
  expect_invalid(p, true, true, s, "n_walkers");
  s                 = small();
  s.sample_interval = -1;
  expect_invalid(p, true, true, s, ">= 0");
  s       = small();
  s.lanes = 3;
  expect_invalid(p, true, true, s, "lanes");
  kernels::PhysicalParameters q;
  q.dimension = 4;
  expect_invalid(q, true, true, small(), "2 or 3");
  if (!cpu_has_aes_ni())
  {
    s               = small();
    s.random_engine = RandomEngine::ars;
    expect_invalid(p, true, true, s, "AES-NI");
  }
}

TEST(MonteCarloInterface, ResultFilesAreWrittenAtomically)
{
  kernels::PhysicalParameters p;
  p.intruder_mass = 5.0;
  Settings s      = small();
  s.seed          = 9;
  const Result r  = run_monte_carlo(p, true, true, s);

  const auto dir =
      std::filesystem::temp_directory_path() / "granbath_montecarlo_interface_test";
  std::filesystem::remove_all(dir);
  write_results(r, dir);
  for (const auto &entry : std::filesystem::directory_iterator(dir))
    EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();

  std::ifstream        in(dir / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char *key : {"T_tr",
                          "T_tr_stderr",
                          "a2",
                          "a2_stderr",
                          "D_tr",
                          "D_tr_stderr",
                          "collisions",
                          "collisions_per_second",
                          "bound_violations",
                          "collision_rate",
                          "collision_rate_stderr",
                          "initial_decay_rate",
                          "initial_decay_rate_stderr",
                          "energy_balance",
                          "energy_balance_stderr",
                          "walkers",
                          "seed",
                          "threads"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["T_tr"].get<double>(), r.T_tr.value); // full precision round trip
  EXPECT_EQ(j["collisions"].get<std::uint64_t>(), r.collisions);
  EXPECT_EQ(j["seed"].get<std::uint64_t>(), 9u);
  EXPECT_EQ(j["walkers"].get<std::uint64_t>(), 40u);

  std::ifstream ac(dir / "autocorrelation.csv");
  std::string   line;
  std::getline(ac, line);
  EXPECT_EQ(line, "t,C,stderr");
  std::size_t rows = 0;
  while (std::getline(ac, line))
    ++rows;
  EXPECT_EQ(rows, r.C.size());

  std::ifstream hist(dir / "histogram.csv");
  std::getline(hist, line);
  EXPECT_EQ(line, "vx,vy,density,stderr");
  rows = 0;
  while (std::getline(hist, line))
    ++rows;
  EXPECT_EQ(rows, 16u);
  std::filesystem::remove_all(dir);
}

TEST(MonteCarloInterface, BoundViolationsAreCounted)
{
  // Without the noise margin the bound B = |V - u| at the start of a horizon is
  // exceeded whenever the bath noise pushes |V - u| up before a candidate: about
  // half of the candidates. With the default margin none in ~1e6 candidates.
  kernels::PhysicalParameters p;
  p.intruder_mass                = 2.0;
  Settings s                     = small();
  s.n_walkers                    = 200;
  s.measurement_relaxation_times = 200;
  s.bound_sigmas                 = 0.0;
  const Result loose             = run_monte_carlo(p, true, true, s);
  EXPECT_GT(loose.bound_violations, loose.candidates / 10);
  s.bound_sigmas     = Settings{}.bound_sigmas;
  const Result tight = run_monte_carlo(p, true, true, s);
  EXPECT_EQ(tight.bound_violations, 0u);
  EXPECT_GT(tight.candidates, 100000u);
}

namespace
{
  /// In a child process: a run interrupted before it starts, its files
  /// written to \p dir; 0 if it did as the test below says.
  int
  interrupted_at_once(const std::filesystem::path &dir)
  {
    request_interrupt(SIGTERM);
    const kernels::PhysicalParameters p;
    const Result                      r = run_monte_carlo(p, true, true, small());
    write_results(r, dir);
    std::ifstream h(dir / "histogram.csv"), c(dir / "autocorrelation.csv");
    std::string   line;
    std::getline(h, line);
    const bool header = line == "vx,vy,density,stderr" && !std::getline(h, line);
    std::getline(c, line);
    const bool c_header = line == "t,C,stderr" && !std::getline(c, line);
    return !r.complete && r.n_batches_done == 0 && header && c_header &&
                   std::isnan(r.T_tr.value)
               ? 0
               : 3;
  }
} // namespace

// A signal before the first batch completes (a sweep's next point after the
// signal, or a signal in the first seconds): no batch done, no estimate, and
// the result files are written with their headers only. The histogram
// writer once indexed the empty histogram and crashed (SIGSEGV). The
// interrupt flag never clears, so the case runs in a child process.
TEST(MonteCarloInterface, InterruptedBeforeAnyBatchWritesEmptyFiles)
{
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const auto dir =
      std::filesystem::temp_directory_path() / "granbath_mc_interrupted_at_once";
  std::filesystem::remove_all(dir);
  EXPECT_EXIT(std::exit(interrupted_at_once(dir)), ::testing::ExitedWithCode(0), "");
  std::filesystem::remove_all(dir);
}

TEST(MonteCarloInterface, SpheresSayTheirDimension)
{
  // d = 3 runs with and without the jump moments; the summary names the
  // dimension and has three mean components.
  kernels::PhysicalParameters p;
  p.dimension             = 3;
  p.intruder_mass         = 5.0;
  Settings s              = small();
  s.evaluate_jump_moments = false;
  const Result r          = run_monte_carlo(p, true, true, s);
  EXPECT_EQ(r.dimension, 3u);
  const nlohmann::json j = summary_json(r);
  EXPECT_EQ(j.at("dimension"), 3);
  EXPECT_EQ(j.at("mean_velocity").size(), 3u);
  EXPECT_TRUE(std::isnan(r.kernel_collision_rate.value));
  EXPECT_TRUE(std::isfinite(r.D_tr.value));
  EXPECT_EQ(run_monte_carlo(p, true, false, small()).dimension, 3u);
  // With the jump moments the kernel's collision rate is measured.
  EXPECT_TRUE(std::isfinite(
      run_monte_carlo(p, true, true, small()).kernel_collision_rate.value));
  p.dimension = 2;
  EXPECT_EQ(
      summary_json(run_monte_carlo(p, true, true, small())).at("mean_velocity").size(),
      2u);
}
