#include "output.h"

#include <kernels/text.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/parameter_handler.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <pthread.h>
#include <sstream>
#include <sys/wait.h>
#include <system_error>

#ifndef GRANBATH_SCRIPTS_DIR
#define GRANBATH_SCRIPTS_DIR "scripts"
#endif

namespace granbath
{
  void
  OutputSettings::declare_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Output");
    {
      prm.declare_entry("Directory",
                        "output",
                        dealii::Patterns::Anything(),
                        "Where results go (created; must be writable). The command "
                        "line's --output overrides it.");
      prm.declare_entry("Snapshots",
                        "false",
                        Bool(),
                        "Write a VTU snapshot of P at every output time.");
      prm.declare_entry(
          "Progress",
          "true",
          Bool(),
          "Show a progress line on stderr for runs longer than a moment.");
      prm.declare_entry("Plot",
                        "true",
                        Bool(),
                        "Draw a PNG of the run's result after its data files "
                        "(scripts/plot_<task>.py with /usr/bin/python3 and "
                        "matplotlib; where they fail, a warning, never a failed "
                        "run; docs/plots.md).");
      prm.declare_entry(
          "Checkpoint interval",
          "0",
          dealii::Patterns::Double(0),
          "Minutes between checkpoints (checkpoint.json in the output directory) of "
          "Task = evolve, monte-carlo and compare, from which granbath --resume DIR "
          "continues; 0 = none on a timer. A SIGINT or SIGTERM always writes one "
          "(docs/stability.md).");
    }
    prm.leave_subsection();
  }

  void
  OutputSettings::parse_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Output");
    directory                   = prm.get("Directory");
    snapshots                   = prm.get_bool("Snapshots");
    progress                    = prm.get_bool("Progress");
    plot                        = prm.get_bool("Plot");
    checkpoint_interval_minutes = prm.get_double("Checkpoint interval");
    prm.leave_subsection();
  }

  void
  prepare_output_directory(const std::string &directory, const std::string &parameter)
  {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(directory, ec);
    AssertThrow(!ec && fs::is_directory(directory),
                dealii::ExcMessage(parameter + " = '" + directory +
                                   "' cannot be created (" + ec.message() +
                                   "). Choose a writable directory."));
    const fs::path probe = fs::path(directory) / ".granbath-write-probe";
    {
      std::ofstream out(probe);
      AssertThrow(
          out.good(),
          dealii::ExcMessage(parameter + " = '" + directory +
                             "' is not writable. Choose a writable directory."));
    }
    fs::remove(probe, ec);
  }

  void
  write_file_atomically(const std::string &path, const std::string &content)
  {
    const std::string tmp = path + ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary);
      out << content;
      out.close();
      AssertThrow(out.good(), dealii::ExcMessage("could not write '" + tmp + "'"));
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    AssertThrow(!ec,
                dealii::ExcMessage("could not rename '" + tmp + "' to '" + path +
                                   "': " + ec.message()));
  }

  namespace
  {
    std::string
    shell_quote(const std::string &s)
    {
      std::string q = "'";
      for (const char c : s)
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      return q + "'";
    }
  } // namespace

  PlotOutcome
  run_plot_script(const std::string              &script,
                  const std::vector<std::string> &inputs,
                  const std::string              &png)
  {
    const char       *env    = std::getenv("GRANBATH_PYTHON");
    const std::string python = env != nullptr && *env ? env : "/usr/bin/python3";
    const std::string path   = std::string(GRANBATH_SCRIPTS_DIR) + "/" + script;
    // The plot ignores SIGINT and SIGTERM (inherited through exec; Python
    // keeps an ignored SIGINT): a signal to the run's process group (Ctrl-C,
    // mpirun forwarding one to its ranks) must not kill the plot of a point
    // or run that is complete. It takes a second or two. The signals are
    // blocked in this thread (and so in the child it forks) until the trap is
    // set: a signal in between would otherwise kill the shell. They reach
    // the run's handler when unblocked.
    std::string command =
        "trap '' INT TERM; exec " + shell_quote(python) + " " + shell_quote(path);
    for (const auto &input : inputs)
      command += " " + shell_quote(input);
    command += " " + shell_quote(png) + " 2>&1";
    sigset_t stop_signals, before;
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGINT);
    sigaddset(&stop_signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stop_signals, &before);
    FILE *pipe = popen(command.c_str(), "r");
    pthread_sigmask(SIG_SETMASK, &before, nullptr);
    if (pipe == nullptr)
      return {"could not start " + python};
    std::string output;
    char        buffer[512];
    while (std::fgets(buffer, sizeof buffer, pipe) != nullptr)
      output += buffer;
    const int status = pclose(pipe);
    if (status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0)
      return {};
    if (status != -1 && WIFSIGNALED(status))
      return {python + " scripts/" + script + " was killed by signal " +
                  std::to_string(WTERMSIG(status)),
              WTERMSIG(status)};
    // The last line says why (the script's own message, or the shell's).
    std::istringstream lines(output);
    std::string        last;
    for (std::string line; std::getline(lines, line);)
      if (!collapse_blanks(line).empty())
        last = collapse_blanks(line);
    return {python + " scripts/" + script + " failed" +
            (status != -1 && WIFEXITED(status)
                 ? " (exit " + std::to_string(WEXITSTATUS(status)) + ")"
                 : std::string()) +
            (last.empty() ? "" : ": " + printable(last))};
  }
} // namespace granbath
