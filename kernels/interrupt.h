#pragma once
// The interruption flag of a run: SIGINT and SIGTERM only record the signal
// (an async-signal-safe store into a lock-free atomic); the long loops (the
// evolve integrator, the Monte Carlo's walker claims, compare's rows) poll
// interrupt_requested() and stop at the next point where their state is
// complete (docs/stability.md, "Interruption and resume"). It lives in the
// lowest layer because the FE and Monte Carlo layers both poll it and neither
// may include the other.

#include <stdexcept>
#include <string>

namespace granbath
{
  /// Thrown by a long phase that an interruption stops before any state of
  /// the run is complete (the jump-kernel assembly, a stationary solve):
  /// nothing of it is worth keeping. The task that catches it writes what
  /// the run had (app/run.h, RunRecord::finish_interrupted).
  class Interrupted : public std::runtime_error
  {
  public:
    explicit Interrupted(const std::string &phase)
        : std::runtime_error("interrupted during " + phase), during(phase)
    {
    }
    /// The phase the signal stopped, e.g. "the jump-kernel assembly".
    std::string during;
  };

  /// Throw Interrupted naming \p during if a signal came.
  void
  stop_if_interrupted(const std::string &during);

  /// Install the SIGINT/SIGTERM handlers (idempotent). A second signal of
  /// the same kind while the first is being handled terminates at once (the
  /// default action is restored), so a hung run can still be stopped.
  void
  install_interrupt_handlers();

  /// The signal received since the handlers were installed (SIGINT or
  /// SIGTERM), or 0.
  int
  interrupt_signal();

  /// Whether a run should stop at its next complete state.
  inline bool
  interrupt_requested()
  {
    return interrupt_signal() != 0;
  }

  /// Set the flag as a signal would (tests).
  void
  request_interrupt(int signal);
} // namespace granbath
