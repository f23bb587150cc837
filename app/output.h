#pragma once
// Where a run's results go (subsection Output) and how they are written.
// Output files are written whole: to NAME.tmp in the same directory, then
// renamed over NAME (atomic on POSIX), so a crash or a bad run never leaves a
// half-written file and never clobbers a previous good one.

#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace granbath
{
  /// Subsection Output; declares and parses itself.
  struct OutputSettings
  {
    std::string directory;
    bool        snapshots;
    bool        progress;
    bool        plot = true;                     ///< draw the run's PNG (docs/plots.md)
    double      checkpoint_interval_minutes = 0; ///< 0: only on a signal

    static void
    declare_parameters(dealii::ParameterHandler &prm);
    void
    parse_parameters(dealii::ParameterHandler &prm);
  };

  /// Create \p directory (and parents) and check that it is writable; throws a
  /// user-facing dealii::ExcMessage naming \p parameter otherwise.
  void
  prepare_output_directory(const std::string &directory, const std::string &parameter);

  /// Write \p content to \p path atomically.
  void
  write_file_atomically(const std::string &path, const std::string &content);

  /// Run scripts/\p script (the repository's, by /usr/bin/python3 or the
  /// interpreter GRANBATH_PYTHON names) as `python SCRIPT INPUTS... PNG`.
  /// PlotOutcome::failure is "" on success, else why not in one line: the
  /// last line the script printed (its own message, or Python's
  /// ModuleNotFoundError for a missing matplotlib). A plot never fails a run
  /// (docs/plots.md); a plot killed by a signal (mpirun's SIGKILL to every
  /// process of a rank after it forwarded SIGTERM) says so in killed_by.
  struct PlotOutcome
  {
    std::string failure;
    /// The signal that killed the script, or 0.
    int killed_by = 0;
  };

  PlotOutcome
  run_plot_script(const std::string              &script,
                  const std::vector<std::string> &inputs,
                  const std::string              &png);
} // namespace granbath
