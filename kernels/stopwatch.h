#pragma once
// The one timer of the project: wall-clock seconds since construction (or the
// last restart). It lives in the lowest layer because every layer times its
// work (assembly, solves, Monte Carlo throughput, tasks).

#include <chrono>

namespace granbath
{
  class Stopwatch
  {
  public:
    Stopwatch() : start(std::chrono::steady_clock::now())
    {
    }
    /// Seconds since construction or the last restart().
    double
    seconds() const
    {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
    }
    void
    restart()
    {
      start = std::chrono::steady_clock::now();
    }

  private:
    std::chrono::steady_clock::time_point start;
  };
} // namespace granbath
