#pragma once
// The interruption flag of a run: SIGINT and SIGTERM only record the signal
// (an async-signal-safe store into a lock-free atomic); the long loops (the
// evolve integrator, the Monte Carlo's walker claims, compare's rows) poll
// interrupt_requested() and stop at the next point where their state is
// complete (docs/stability.md, "Interruption and resume"). It lives in the
// lowest layer because the FE and Monte Carlo layers both poll it and neither
// may include the other.

namespace granbath
{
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
