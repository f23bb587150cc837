#pragma once
// The tasks, one file each in app/tasks/, listed in app/task_registry.cc.
#include <app/task_registry.h>

namespace granbath::tasks
{
  /// Task = evolve: P(V,t) from the initial condition (fe_solve.cc).
  TaskEntry
  evolve();
  /// Task = stationary: the stationary state by a direct solve (fe_solve.cc).
  TaskEntry
  stationary();
  /// Task = monte-carlo: the exact master equation sampled (monte_carlo.cc).
  TaskEntry
  monte_carlo();
  /// Task = compare: every FE gas model against the Monte Carlo (compare.cc).
  TaskEntry
  compare();
  /// Task = sweep: the base task at every point of one or two swept scene
  /// entries (sweep.cc, docs/sweeps.md).
  TaskEntry
  sweep();
  /// Task = convergence: a base task over a ladder of resolutions, errors and
  /// observed orders in work_precision.csv/.json/.png (convergence.cc,
  /// docs/accuracy.md).
  TaskEntry
  convergence();
} // namespace granbath::tasks
