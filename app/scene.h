#pragma once
// A scene: everything a run needs, read from a deal.II .prm file.
//
// Validation happens in three layers: patterns for single values (deal.II
// reports file, line, value and the expected pattern), each effect's own
// consistency, and the cross-parameter checks of parse_scene() together with
// the task's own (TaskEntry::validate, app/task_registry.h). User mistakes
// throw with a message naming the parameter path, the value and the fix.

#include <app/check.h>
#include <app/output.h>
#include <solver/settings.h>

#include <deal.II/base/parameter_handler.h>

#include <string>
#include <vector>

namespace granbath
{
  /// A parsed and validated scene: the FE layer's settings plus what only the
  /// application needs.
  struct Scene : FeSettings
  {
    std::string              file;
    std::string              task = "evolve"; ///< a name in the task registry
    OutputSettings           output;
    std::vector<std::string> warnings;
    /// Expectations/Checks, parsed and validated by read_scene() (app/check.h).
    std::vector<Expectation> expectations;
    /// Expectations/Recorded by: the build that recorded them, or empty.
    std::string recorded_by;
  };

  /// Declare every parameter (scene, effects, tasks) in \p prm.
  void
  declare_scene_parameters(dealii::ParameterHandler &prm);

  /// Read \p file into \p prm (already declared) and build the scene. Throws
  /// dealii::ExceptionBase with a user-facing message on bad input.
  Scene
  read_scene(dealii::ParameterHandler &prm, const std::string &file);

  /// Read \p file into \p prm (already declared) without building the scene:
  /// the first half of read_scene() (includes resolved relative to the file).
  /// A sweep uses it to re-read its scene for every point.
  void
  read_scene_file(dealii::ParameterHandler &prm, const std::string &file);

  /// Build the scene from an already parsed handler (tests use this).
  Scene
  parse_scene(dealii::ParameterHandler &prm);

  /// Every entry declared in \p prm as its scene path, subsections joined by
  /// '/' ("Physics/Intruder mass", "Task"), sorted.
  std::vector<std::string>
  parameter_paths(const dealii::ParameterHandler &prm);

  /// Set the entry at scene path \p path (as parameter_paths() spells it) to
  /// \p value, as a `set` line in the scene would. Throws a user-facing
  /// dealii::ExcMessage naming the path, the value and the entry's pattern if
  /// the pattern rejects the value; \p path must name a declared entry.
  void
  set_parameter(dealii::ParameterHandler &prm,
                const std::string        &path,
                const std::string        &value);

  /// The pattern of the entry at scene path \p path as deal.II describes it,
  /// e.g. "[Double 0...1 (inclusive)]"; empty if \p path names no entry.
  std::string
  parameter_pattern(const dealii::ParameterHandler &prm, const std::string &path);

  /// Warn (into \p scene.warnings) for every non-default value below
  /// \p path (a subsection or a single entry, e.g. {"Monte Carlo"}) of the
  /// parsed handler: \p reason says why it is ignored. A silently ignored
  /// parameter is the classic scene bug.
  void
  warn_if_set(Scene                          &scene,
              const std::vector<std::string> &path,
              const std::string              &reason);
} // namespace granbath
