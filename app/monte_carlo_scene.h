#pragma once
// The master-equation Monte Carlo (monte_carlo/) set up from a scene: its
// parameters (subsection Monte Carlo), settings, run and summary block. Shared
// by the tasks that run it (app/tasks/monte_carlo.cc, app/tasks/compare.cc).
//
// The scene's physics and effects are used as they are: Effects/Bath switches
// the bath, Effects/Gas model != none switches the gas collisions on, and
// Effects/Enskog correction sets g2 (in Physics, through the gas state). The
// Monte Carlo always samples the *exact* collision process of the master
// equation: which FE gas model the scene names (langevin, kramers-moyal, ...)
// only says that the gas acts, and the run report says so.
//
// Times are given in relaxation times: the Monte Carlo's time unit,
// monte_carlo_time_unit() (M/Gamma of the scene's Langevin theory, the FE
// solver's scaled time, except for an intruder lighter than the grains),
// the histogram half width in
// reference thermal speeds sqrt(T_ref/M) (the FE domain convention, T_ref the
// Langevin T_tr of the active sources).

#include <app/run.h>
#include <app/scene.h>
#include <monte_carlo/monte_carlo.h>

#include <deal.II/base/parameter_handler.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace granbath
{
  /// Declare subsection 'Monte Carlo' in \p prm (at the top level).
  void
  declare_monte_carlo_parameters(dealii::ParameterHandler &prm);

  /// The engine's settings from subsection 'Monte Carlo' of the scene's
  /// parameters, times converted to physical units. Throws a user-facing
  /// dealii::ExcMessage naming the parameter for inconsistent values (the
  /// patterns have checked the single values). Progress is off; the caller
  /// decides.
  monte_carlo::Settings
  monte_carlo_settings(const Scene &scene);

  /// The unit of the subsection's times: monte_carlo::time_unit of the
  /// scene's sources (M/Gamma, or longer for a light intruder).
  double
  monte_carlo_time_unit(const Scene &scene);

  /// Checkpoints of the Monte Carlo in \p record (checkpoint.json
  /// {"batches": ...} every Output/Checkpoint interval), and the batches of
  /// the checkpoint \p record resumes from, if any.
  void
  set_checkpoints(RunRecord             &record,
                  const Scene           &scene,
                  monte_carlo::Settings &settings);

  /// Run the Monte Carlo of \p scene with \p settings (the sources that act:
  /// Effects/Bath and Effects/Gas model != none).
  monte_carlo::Result
  run_scene_monte_carlo(const Scene &scene, const monte_carlo::Settings &settings);

  /// What the Monte Carlo simulates for \p scene, one line per source.
  std::vector<std::string>
  monte_carlo_effect_summaries(const Scene &scene);

  /// The summary block of a Monte Carlo run: the engine's fields plus "task",
  /// "scene", "effects", "physics", "theory", "notes" and "warnings".
  nlohmann::json
  monte_carlo_summary(const Scene &scene, const monte_carlo::Result &result);

  /// The checks of a scene that runs the Monte Carlo: its settings
  /// (monte_carlo_settings), and the gas model must be one of the paper's
  /// physics (a solver-test model has no collision process to sample).
  void
  validate_monte_carlo_scene(const Scene &scene);
  /// The numeric keys of monte_carlo_summary() (TaskEntry::quantities
  /// patterns), from the Monte Carlo's own summary of an empty result.
  std::vector<std::string>
  monte_carlo_quantities();
} // namespace granbath
