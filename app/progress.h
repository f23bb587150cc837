#pragma once
// A progress line for phases that are one long library call (a sparse LU, a
// GMRES solve, ARPACK): a thread prints "granbath: WHAT, N s elapsed" on
// stderr while the phase runs, whether or not stderr is a terminal (on a
// terminal one line rewritten every second, otherwise one line every 5 s),
// starting after the first interval, so short phases print nothing
// (docs/stability.md, "Progress of long runs").

#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace granbath
{
  class Heartbeat
  {
  public:
    /// Print while this object lives, if \p enabled.
    Heartbeat(bool enabled, std::string what);
    ~Heartbeat();
    Heartbeat(const Heartbeat &) = delete;
    Heartbeat &
    operator=(const Heartbeat &) = delete;

    /// What the line says from now on (e.g. the next step of the phase).
    void
    set(const std::string &what);

  private:
    void
    run();

    std::string             what;
    bool                    done    = false;
    bool                    printed = false;
    bool                    tty;
    std::mutex              mutex;
    std::condition_variable wake;
    std::thread             thread;
  };
} // namespace granbath
