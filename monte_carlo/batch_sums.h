#pragma once
// Internal: the raw sums one batch of walkers contributes, and the analysis that
// turns them into estimates with error bars. Sums, not averages, so batches can be
// added (pooled estimate) and subtracted (jackknife) exactly as the data would.

#include "monte_carlo.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <vector>

namespace granbath::monte_carlo::internal
{
  struct BatchSums
  {
    double n_walkers = 0;
    double n_samples = 0;                  ///< velocity samples (all walkers)
    double time      = 0;                  ///< measured walker-time
    double s1[3]     = {0, 0, 0};          ///< sum V
    double s2[6]     = {0, 0, 0, 0, 0, 0}; ///< sum VxVx, VxVy, VyVy, VxVz, VyVz, VzVz
    double s3[3]     = {0, 0, 0};          ///< sum |V|^2 V
    double s4        = 0;                  ///< sum |V|^4
    double v_dot_D1  = 0;                  ///< sum V.D1(V)
    double trace_D2  = 0;                  ///< sum tr D2(V)
    double rate      = 0;                  ///< sum r(V)
    double measured_collisions = 0;
    double jump_squared        = 0; ///< sum |Delta V|^2 over measured collisions

    std::uint64_t collisions = 0, candidates = 0, cap_events = 0, violations = 0;

    std::vector<double> histogram; ///< counts, n_bins^2
    double              outside = 0;
    /// sum over walkers of sum_i (x_i x_{i+l} + y_i y_{i+l} (+ z_i z_{i+l})),
    /// l = 0..max_lag
    std::vector<double> correlation;

    BatchSums() = default;
    BatchSums(const unsigned int n_bins, const unsigned int n_lags)
        : histogram(static_cast<std::size_t>(n_bins) * n_bins, 0.0),
          correlation(n_lags + 1, 0.0)
    {
    }

    void
    add(const BatchSums &o, double sign = 1.0);
  };

  /// A batch's sums as JSON (its doubles round-trip exactly) and back.
  nlohmann::json
  batch_to_json(const BatchSums &b);
  BatchSums
  batch_from_json(const nlohmann::json &j);

  /// What the analysis needs to know about the run.
  struct AnalysisContext
  {
    unsigned int  dimension;
    double        intruder_mass;
    double        bath_rate; ///< gamma_b/M, 0 without the bath
    double        bath_temperature;
    bool          centred;
    bool          have_jump_moments;
    double        sample_interval;
    std::uint64_t n_samples_per_walker;
    unsigned int  n_lags;
    double        cutoff_time; ///< largest D_tr trapezoid end
  };

  /// Fill the estimates of \p result from the per-batch sums.
  void
  analyse(const std::vector<BatchSums> &batches,
          const AnalysisContext        &context,
          Result                       &result);
} // namespace granbath::monte_carlo::internal
