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

  /// Run \p scene; returns the summary that was written to summary.json.
  nlohmann::json
  run_scene(const Scene &scene, const RunOptions &options);
} // namespace granbath
