#include "interrupt.h"

#include <atomic>
#include <csignal>

namespace granbath
{
  namespace
  {
    std::atomic<int> received{0};
    static_assert(std::atomic<int>::is_always_lock_free,
                  "the signal handler needs a lock-free atomic");

    extern "C" void
    handle_signal(const int signal)
    {
      received.store(signal, std::memory_order_relaxed);
      // The next one of this kind kills the process (the default action).
      std::signal(signal, SIG_DFL);
    }
  } // namespace

  void
  install_interrupt_handlers()
  {
    std::signal(SIGINT, handle_signal);
    std::signal(SIGTERM, handle_signal);
  }

  int
  interrupt_signal()
  {
    return received.load(std::memory_order_relaxed);
  }

  void
  stop_if_interrupted(const std::string &during)
  {
    if (interrupt_requested())
      throw Interrupted(during);
  }

  void
  request_interrupt(const int signal)
  {
    received.store(signal, std::memory_order_relaxed);
  }
} // namespace granbath
