#pragma once
// Master-equation Monte Carlo of the intruder velocity (no FE dependency).
//
// Independent walkers, each an exact realisation of the master equation: gas
// collisions as an inhomogeneous Poisson process sampled by thinning a majorant
// (collision.h), the bath by its exact Ornstein-Uhlenbeck transition between
// events. No time step anywhere. See docs/monte_carlo.md for the algorithm, the
// bound argument, the estimators and their error bars.
//
// Units: physical (those of kernels::PhysicalParameters). Two dimensions
// (disks) or three (spheres), as PhysicalParameters::dimension says.

#include <kernels/gas.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace granbath::monte_carlo
{
  enum class RandomEngine
  {
    automatic, ///< ars where the CPU has AES-NI, else philox
    ars,       ///< Random123 ARS-7 (AES-NI), ziggurat normals, lock-step engine
    philox,    ///< Random123 Philox4x64-10, ziggurat normals, lock-step engine
    mt19937,   ///< std::mt19937 + std::normal_distribution, scalar engine (baseline)
  };

  /// Everything a run needs besides the physics. Times in physical units unless
  /// the name says "relaxation_times": then in the run's time unit,
  /// time_unit() (the Langevin M/Gamma, or longer for an intruder lighter
  /// than the grains). A zero where marked means "automatic".
  struct Settings
  {
    std::uint64_t n_walkers = 2000;
    std::uint64_t seed      = 1;
    unsigned int  n_threads = 0; ///< 0: std::thread::hardware_concurrency()

    double burn_in_relaxation_times     = 10.0;
    double measurement_relaxation_times = 100.0; ///< used if measurement_time <= 0
    double measurement_time             = 0.0; ///< per walker; > 0 overrides the above
    double sample_interval              = 0.0; ///< 0: 0.25 time units
    double max_lag                      = 0.0; ///< of C(t); 0: 8 time units
    /// D_tr: trapezoid up to the first lag where C < 3 stderr, at most this far.
    double correlation_cutoff_relaxation_times = 5.0;

    /// L of [-L,L]^2 (of (V_x, V_y)); 0: 5 sqrt(T_tr/M) + |<V>|
    double       histogram_half_width = 0.0;
    unsigned int n_histogram_bins     = 64; ///< per axis

    unsigned int n_batches = 20; ///< >= 20 batches of walkers for the error bars

    /// Evaluate r(V), V.D1, tr D2 at every sample (initial decay rate, energy
    /// balance, kernel collision rate) with kernels::KramersMoyalCoefficients<d>:
    /// two Bessel evaluations per sample in 2D, three Kummer series or erf/exp
    /// closed forms in 3D.
    bool evaluate_jump_moments = true;

    /// Noise margin of the bath bound, in standard deviations of the OU noise
    /// over the candidate horizon (see docs/monte_carlo.md). The bound fails with
    /// probability exp(-bound_sigmas^2/2) per candidate (1e-31 at 12); every failure
    /// is counted in Result::bound_violations. Small values exist only to test that
    /// counter: below ~8 the simulation is no longer exact.
    double bound_sigmas = 12.0;

    /// Walkers per thread advanced together by the lock-step engine: 0 =
    /// automatic (4 where the CPU has AVX2, else 2), or 2, 4. Results do not
    /// depend on it (tested); it exists for that test and for benchmarks.
    unsigned int lanes = 0;
    /// Use the AVX2 version of the lock-step event loop where the CPU has AVX2
    /// (false: the SSE2 version, as on a CPU without AVX2; for benchmarks).
    bool allow_avx2 = true;

    bool         progress      = true; ///< progress line on stderr, ~1/s
    RandomEngine random_engine = RandomEngine::automatic;

    /// Interruption and resume (docs/stability.md). The run polls
    /// interrupt_requested() (kernels/interrupt.h) before each walker and
    /// within walkers, and then stops: its result is the batches completed so
    /// far (Result::complete false). A batch's sums depend only on (seed, its
    /// walkers), so a run given the completed batches of an interrupted one
    /// (Result::batches_state, here) runs only the others and ends bitwise
    /// equal to an uninterrupted run.
    nlohmann::json resume_batches;
    /// Called with the state of the batches done so far (for resume_batches)
    /// about every checkpoint_interval_s seconds (0: never), on the calling
    /// thread.
    std::function<void(const nlohmann::json &)> checkpoint;
    double                                      checkpoint_interval_s = 0;

    /// Several processes share the run (docs/parallel.md): this one runs
    /// the batches b with b % n_parts == part, then exchange() is given the
    /// state of the batches it has (as Result::batches_state) and returns
    /// the union over all parts (the application passes an MPI all-gather),
    /// which every part analyses. Since a batch's sums depend only on (seed,
    /// its walkers), the result is bitwise that of one process. exchange
    /// is required when n_parts > 1.
    unsigned int                                          part = 0, n_parts = 1;
    std::function<nlohmann::json(const nlohmann::json &)> exchange;
  };

  /// A value with its standard error (one standard deviation).
  struct Estimate
  {
    double value = std::numeric_limits<double>::quiet_NaN();
    double error = std::numeric_limits<double>::quiet_NaN();
  };

  struct Result
  {
    // What was run.
    bool          bath = false, gas = false;
    unsigned int  dimension = 2;
    std::uint64_t n_walkers = 0, seed = 0;
    unsigned int  n_threads = 0, n_batches = 0;
    std::string   random_engine;
    double        relaxation_time = 0; ///< Langevin M/Gamma
    /// The unit of every Settings::*_relaxation_times (time_unit()).
    double        time_unit         = 0;
    double        burn_in_time      = 0;
    double        measurement_time  = 0; ///< per walker
    double        sample_interval   = 0;
    std::uint64_t n_samples         = 0; ///< per walker
    double        candidate_horizon = 0; ///< cap on a candidate wait (bath + gas only)
    double        bound_margin      = 0; ///< B - |V - u| at the start of a horizon
    /// Whether moments and C(t) are about V - <V> (gas on with u != 0) or about V
    /// itself (the stationary mean is then exactly zero by symmetry).
    bool centred = false;

    // Estimates (error bars from the scatter of independent batches of walkers).
    Estimate                T_tr;          ///< M <|dV|^2>/d
    Estimate                a2;            ///< <|dV|^4>/((1 + 2/d)<|dV|^2>^2) - 1
    std::array<Estimate, 3> mean_velocity; ///< d components (z unset in 2D)
    Estimate collision_rate;        ///< accepted collisions per unit time per walker
    Estimate kernel_collision_rate; ///< <r(V)> over the samples
    /// collision_rate - kernel_collision_rate: zero if sampler and kernel agree.
    Estimate collision_rate_balance;
    Estimate jump_squared; ///< <|Delta V|^2> per collision
    /// <|Delta V|^2> per unit time minus 2 <tr D2>: zero if sampler and kernel agree.
    Estimate jump_variance_balance;
    Estimate initial_decay_rate; ///< -C'(0)/C(0) = (a<|V|^2> - <V.D1>)/<|dV|^2>
    /// 2<V.D1> + 2<tr D2> - 2a<|V|^2> + 2 d a T_b/M (a = gamma_b/M, bath terms only
    /// with the bath): zero at stationarity.
    Estimate energy_balance;
    Estimate D_tr; ///< integral of C(t); error by jackknife over batches

    // Details of the D_tr integral.
    double D_tr_cutoff_time = 0; ///< end of the trapezoid
    double D_tr_tail        = 0; ///< fitted exponential tail beyond the cutoff
    double D_tr_tail_rate   = 0; ///< its decay rate

    // Counters over all walkers, burn-in included.
    std::uint64_t collisions            = 0; ///< accepted collisions
    std::uint64_t candidates            = 0;
    std::uint64_t cap_events            = 0; ///< candidate horizons that expired
    std::uint64_t bound_violations      = 0; ///< candidates with |V - u| > B: must be 0
    double        wall_seconds          = 0;
    double        collisions_per_second = 0;

    // C(t) = <dV_x(t) dV_x(0)>, averaged over the d components, on the sampling
    // grid.
    std::vector<double> lag_time, C, C_error;

    // Histogram density of P(V) on [-L, L]^2 (in 3D the marginal of (V_x, V_y),
    // V_z integrated out), bin (i, j) at index i * n + j with i along V_x; error
    // from batch scatter.
    double              histogram_half_width = 0;
    unsigned int        n_histogram_bins     = 0;
    std::vector<double> histogram, histogram_error;
    double              histogram_outside_fraction = 0;

    /// False if an interruption stopped the run: the estimates are those of
    /// the n_batches_done batches completed.
    bool         complete       = true;
    unsigned int n_batches_done = 0;
    nlohmann::json
        batches_state; ///< the completed batches, for Settings::resume_batches
  };

  /// The run's time unit, in which every Settings::*_relaxation_times and the
  /// automatic sample interval and lag window count: the Langevin relaxation
  /// time M/Gamma, or 1/(gamma_b/M + r(u)) where the gas's gamma_g/M exceeds
  /// its collision rate r(u) at the gas's mean velocity. An intruder lighter
  /// than the grains cannot relax faster than its collisions come, and its
  /// velocity correlations outlive M/Gamma (docs/monte_carlo.md, "The time
  /// unit"). Elsewhere (the paper's scenes, M >= 1) it is M/Gamma.
  double
  time_unit(const kernels::PhysicalParameters &p, bool bath, bool gas);

  /// The memory a run needs, in bytes: each thread's velocity series and
  /// FFT buffers (n_samples, the FFT length, per lane), the walker results of
  /// the batches in progress (n_walkers / n_batches per batch, one per thread
  /// and one more), the batches' histograms and correlations, and their
  /// checkpoint JSON. \p what gets the breakdown in words.
  double
  memory_estimate(const kernels::PhysicalParameters &p,
                  bool                               bath,
                  bool                               gas,
                  const Settings                    &settings,
                  std::string                       *what = nullptr);

  /// Whether the ars engine can run here (AES-NI in this build and this CPU).
  bool
  cpu_has_aes_ni();

  /// Run the master-equation Monte Carlo for the sources that act (\p bath and/or
  /// \p gas, at least one). Throws std::invalid_argument on bad settings.
  Result
  run_monte_carlo(const kernels::PhysicalParameters &p,
                  bool                               bath,
                  bool                               gas,
                  const Settings                    &settings);

  /// The scalar results as JSON (the summary.json fields).
  nlohmann::json
  summary_json(const Result &result);

  /// Write summary.json, autocorrelation.csv (t, C, stderr) and histogram.csv
  /// (vx, vy, density, stderr) into \p directory, each atomically (NAME.tmp, then
  /// rename).
  void
  write_results(const Result &result, const std::filesystem::path &directory);

  void
  write_summary_json(const Result &result, const std::filesystem::path &file);
  /// autocorrelation.csv (t,C,stderr) and histogram.csv
  /// (vx,vy,density,stderr) as text, 17 digits.
  std::string
  autocorrelation_csv(const Result &result);
  std::string
  histogram_csv(const Result &result);
  void
  write_autocorrelation_csv(const Result &result, const std::filesystem::path &file);
  void
  write_histogram_csv(const Result &result, const std::filesystem::path &file);
} // namespace granbath::monte_carlo
