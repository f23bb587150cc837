#pragma once
// The one explicit list of tasks (Task = ... in a scene). A task declares its
// own parameters, validates the scene for itself (its checks and the
// warnings for parameters it ignores) and runs it through a RunRecord
// (app/run.h). A new task is one file in app/tasks/ and one line here
// (plus its declaration in app/tasks/tasks.h).

#include <app/run.h>
#include <app/scene.h>

#include <deal.II/base/parameter_handler.h>

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace granbath
{
  struct TaskEntry
  {
    std::string name;        ///< value of Task in the scene
    std::string description; ///< for the documentation of Task
    /// The task evolves from the initial condition (the automatic mesh must
    /// cover it; FeSettings::starts_from_initial_condition).
    bool starts_from_initial_condition = false;
    /// The velocity-space dimensions the task runs in (Physics/Dimension).
    std::vector<unsigned int> dimensions = {2};
    /// The task builds the scene's FE effects (its gas model must exist in
    /// the scene's dimension); the Monte Carlo samples the collisions
    /// itself, and any gas model there means "gas on".
    bool builds_effects = true;
    /// The task runs every physics gas model, whatever Effects/Gas model
    /// says (compare): all their subsections are read.
    bool runs_every_gas_model = false;
    /// The task shares its work among the ranks of a distributed run
    /// (RunOptions::distributed, app/parallel.h); otherwise rank 0 runs it.
    bool parallel = false;
    /// Declare the task's own subsections (at the top level); may be empty.
    std::function<void(dealii::ParameterHandler &)> declare_parameters;
    /// The top-level subsection that this task alone reads (e.g. Sweep), or
    /// empty: parse_scene() warns about non-default values in it when another
    /// task runs. (A subsection several tasks read, such as Monte Carlo, is
    /// left empty and each task that ignores it warns in its validate.)
    std::string subsection;
    /// Cross-parameter checks of the task (throw a user-facing
    /// dealii::ExcMessage) and warnings for what it ignores (warn_if_set).
    std::function<void(Scene &)> validate;
    /// The numeric summary keys the task writes, as paths with '*' for any
    /// key or index ("T_tr", "mean_velocity/*"): Expectations/Checks names
    /// are validated against them before the run (app/check.h). Empty: the
    /// names are checked after the run only.
    std::function<std::vector<std::string>()>                        quantities;
    std::function<nlohmann::json(const Scene &, const RunOptions &)> run;
  };

  const std::vector<TaskEntry> &
  task_registry();

  /// "evolve|stationary|..." (the Patterns::Selection of Task).
  std::string
  task_selection();

  /// The documentation of Task: one sentence per task.
  std::string
  task_documentation();

  /// The task called \p name (throws std::logic_error if unknown: the pattern
  /// should have caught it).
  const TaskEntry &
  find_task(const std::string &name);
} // namespace granbath
