#include "task_registry.h"

#include <app/tasks/tasks.h>

#include <stdexcept>

namespace granbath
{
  const std::vector<TaskEntry> &
  task_registry()
  {
    // One line per task.
    static const std::vector<TaskEntry> registry = {
        tasks::evolve(),
        tasks::stationary(),
        tasks::monte_carlo(),
        tasks::compare(),
        tasks::sweep(),
        tasks::convergence(),
    };
    return registry;
  }

  std::string
  task_selection()
  {
    std::string names;
    for (const auto &t : task_registry())
      names += (names.empty() ? "" : "|") + t.name;
    return names;
  }

  std::string
  task_documentation()
  {
    std::string text = "What to compute:";
    for (const auto &t : task_registry())
      text += " '" + t.name + "' " + t.description + ";";
    text.back() = '.';
    return text;
  }

  const TaskEntry &
  find_task(const std::string &name)
  {
    for (const auto &t : task_registry())
      if (t.name == name)
        return t;
    throw std::logic_error("no task '" + name + "' in the registry");
  }
} // namespace granbath
