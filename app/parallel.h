#pragma once
// Several processes (docs/parallel.md): granbath is serial unless mpirun (or
// another MPI launcher) started it; then MPI is initialised through deal.II
// and the tasks that can use the ranks do (Task = sweep: points round-robin;
// Task = monte-carlo: batches of walkers round-robin, their sums exchanged so
// that every rank analyses the same batches as a serial run, bitwise). The
// other tasks run on rank 0 while the other ranks wait. Only this unit
// includes MPI.

#include <memory>
#include <string>
#include <vector>

namespace granbath
{
  /// MPI for the lifetime of the object when an MPI launcher started the
  /// process (its environment says so); nothing otherwise.
  class Parallel
  {
  public:
    Parallel();
    ~Parallel();
    Parallel(const Parallel &) = delete;
    Parallel &
    operator=(const Parallel &) = delete;

  private:
    struct Implementation;
    std::unique_ptr<Implementation> implementation;
  };

  /// The number of processes (1 without MPI) and this one's rank.
  unsigned int
  n_ranks();
  unsigned int
  rank();
  /// The processes on this machine (for the threads each may use).
  unsigned int
  n_local_ranks();

  /// Every rank's \p text, in rank order, on every rank (collective).
  std::vector<std::string>
  all_gather(const std::string &text);

  /// Wait for every rank (collective), sleeping rather than spinning: the
  /// ranks that wait must leave the cores to the one that works.
  void
  barrier();

  /// Whether every rank calls this within \p seconds (collective, but safe
  /// to call while other ranks are still in another collective call: it
  /// has a communicator of its own). After an interruption: the ranks that
  /// stopped together end MPI cleanly, and the others are aborted.
  bool
  all_arrive_within(double seconds);

  /// Give this process's deal.II threads every core, as in a serial run
  /// (deal.II's vector reductions are split by the thread count, so the
  /// count changes results at round-off): for the task rank 0 runs alone.
  void
  use_all_cores();

  /// Stop every rank with \p status (after an error on one of them: the
  /// others may be waiting in a collective call).
  [[noreturn]] void
  abort_all(int status);
} // namespace granbath
