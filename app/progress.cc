#include "progress.h"

#include <kernels/stopwatch.h>

#include <chrono>
#include <cstdio>
#include <unistd.h>

namespace granbath
{
  Heartbeat::Heartbeat(const bool enabled, std::string what_)
      : what(std::move(what_)), tty(isatty(STDERR_FILENO))
  {
    if (enabled)
      thread = std::thread([this] { run(); });
  }

  Heartbeat::~Heartbeat()
  {
    {
      std::lock_guard<std::mutex> lock(mutex);
      done = true;
    }
    wake.notify_all();
    if (thread.joinable())
      thread.join();
    if (printed && tty)
      std::fprintf(stderr, "\n");
  }

  void
  Heartbeat::set(const std::string &w)
  {
    std::lock_guard<std::mutex> lock(mutex);
    what = w;
  }

  void
  Heartbeat::run()
  {
    const Stopwatch              stopwatch;
    const auto                   interval = std::chrono::seconds(tty ? 1 : 5);
    std::unique_lock<std::mutex> lock(mutex);
    while (!wake.wait_for(lock, interval, [this] { return done; }))
    {
      std::fprintf(stderr,
                   "%sgranbath: %s, %.0f s elapsed%s",
                   tty ? "\r" : "",
                   what.c_str(),
                   stopwatch.seconds(),
                   tty ? "   " : "\n");
      std::fflush(stderr);
      printed = true;
    }
  }
} // namespace granbath
