#pragma once
// Running a scene: build the problem for the active effects, do the task, write
// summary.json, timeseries.csv and the effective parameters.

#include <solver/scene.h>

#include <nlohmann/json.hpp>

#include <string>

namespace granbath
{
  struct RunOptions
  {
    std::string output_directory; ///< overrides Output/Directory when not empty
    bool        quiet = false;    ///< no progress line, no report on stdout
  };

  /// The run's output directory (--output over Output/Directory), created and
  /// checked writable; throws a user-facing error naming the parameter.
  std::string
  prepare_run_directory(const Scene &scene, const RunOptions &options);

  /// Run \p scene; returns the summary that was written to summary.json.
  /// Task = monte-carlo and Task = compare are handed to monte_carlo_task.h and
  /// compare_task.h.
  nlohmann::json
  run_scene(const Scene &scene, const RunOptions &options);

  /// The "theory" block of every summary.json: gas state and Langevin theory of
  /// the active sources, and omega = chi sqrt(2 pi) sqrt(T_g/m + T_tr/M), the
  /// collision frequency over the Langevin Gaussian (PHYSICS.md).
  nlohmann::json
  theory_summary(const Scene &scene);

  /// The "physics" block of every summary.json: the scene's physical parameters
  /// under short names (M, m, alpha, phi, T_b, gamma_b, r, R, u, enskog), so that
  /// expectations can state exact formulas.
  nlohmann::json
  physics_summary(const Scene &scene);
} // namespace granbath
