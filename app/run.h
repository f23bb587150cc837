#pragma once
// Running a scene: the task registry picks the task, the task does its work
// through a RunRecord, which owns what every run writes: the output
// directory, the banner, summary.json (one writer; tasks add sections), the
// data files and the effective parameters (docs/architecture.md).

#include <app/scene.h>

#include <nlohmann/json.hpp>

#include <kernels/stopwatch.h>

#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace granbath
{
  /// A run's results in memory (the Python module, docs/python.md): the
  /// summary and the text of every data file the run made, whether or not it
  /// wrote them to a directory; a sweep holds each point's own.
  struct RunCapture
  {
    nlohmann::json                     summary;
    std::map<std::string, std::string> files; ///< name -> content
    std::string                        name;  ///< a sweep point's directory name
    std::vector<RunCapture>            points;
  };

  struct RunOptions
  {
    std::string output_directory; ///< overrides Output/Directory when not empty
    bool        quiet = false;    ///< no progress line, no report on stdout
    /// Continue the interrupted run in output_directory from its
    /// checkpoint.json (granbath --resume DIR).
    bool resume = false;
    /// Several processes run this scene together (app/parallel.h): a task
    /// registered as parallel shares the work among them; any other runs on
    /// rank 0 alone.
    bool distributed = false;
    /// This process writes the run's files and talks (rank 0 of a
    /// distributed run, or a serial run). A record that does not write
    /// computes paths but creates, prints and removes nothing.
    bool writer = true;
    /// Write the output directory (data files, parameters.prm, the plot,
    /// summary.json, checkpoints). false: nothing touches the disk and the
    /// results stay in *capture (which must then be set).
    bool write_files = true;
    /// Where the run leaves its results in memory, or null.
    RunCapture *capture = nullptr;
  };

  /// The "theory" block of every summary.json: gas state and Langevin theory of
  /// the active sources, and omega = chi sqrt(2 pi) sqrt(T_g/m + T_tr/M), the
  /// collision frequency over the Langevin Gaussian (docs/physics.md).
  nlohmann::json
  theory_summary(const Scene &scene);

  /// The "physics" block of every summary.json: the scene's physical parameters
  /// under short names (M, m, alpha, phi, T_b, gamma_b, r, R, u, enskog), so that
  /// expectations can state exact formulas.
  nlohmann::json
  physics_summary(const Scene &scene);

  /// JSON has no NaN: absent values become null.
  nlohmann::json
  number_or_null(double x);

  /// One run's outputs. Construction resolves and checks the output
  /// directory (--output over Output/Directory) and so fails, with a message
  /// naming the parameter, before anything is computed or written.
  /// summary() starts with the blocks every run has (scene, task, physics,
  /// theory, provenance: app/provenance.h); finish() writes the data files,
  /// parameters.prm and, last, summary.json with the warnings and the wall
  /// time, each atomically: a complete summary.json means a complete run. A
  /// record destroyed before finish() (the run failed) removes what it wrote:
  /// the output directory if it created it, else the files it named through
  /// path(); a failed run writes nothing (docs/stability.md).
  class RunRecord
  {
  public:
    RunRecord(const Scene &scene, const RunOptions &options);
    ~RunRecord();
    RunRecord(const RunRecord &) = delete;
    RunRecord &
    operator=(const RunRecord &) = delete;

    /// Keep what was written even if the run fails (a sweep: its complete
    /// points are what a rerun resumes from).
    void
    keep_outputs_on_failure()
    {
      keep_on_failure = true;
    }

    const std::string &
    directory() const
    {
      return output_directory;
    }
    /// Where the results are, for messages: the output directory (or file
    /// \p name in it), or, for a run in memory, the result.
    std::string
    place(const std::string &name = "") const;
    /// Whether the task should report on stdout.
    bool
    talk() const
    {
      return !quiet;
    }
    /// Whether the task should show a progress line on stderr.
    bool
    progress() const
    {
      return progress_enabled;
    }
    /// "granbath: scene FILE, task NAME" + \p what, on stdout unless quiet.
    void
    banner(const std::string &what = "") const;

    nlohmann::json &
    summary()
    {
      return json;
    }
    /// A warning for summary.json's "warnings" (after the scene's own); also
    /// printed on stderr.
    void
    warn(const std::string &warning);
    /// A data file of the run, written by finish().
    void
    add_file(const std::string &name, std::string content);
    /// A data file for the in-memory result alone (RunOptions::capture),
    /// never written to the directory: what a file-based user has in another
    /// form (P at the mesh's points, which the VTU snapshots hold).
    void
    add_memory_file(const std::string &name, std::string content);
    /// Whether a capture asks for the run's results in memory.
    bool
    captures() const
    {
      return capture != nullptr;
    }
    /// Whether the run keeps its results in memory only
    /// (!RunOptions::write_files), whichever rank writes.
    bool
    in_memory_only() const
    {
      return in_memory;
    }
    /// Write the data file \p name now (atomically: tables rewritten as a
    /// run goes, e.g. sweep.csv after every point) into the directory and
    /// the capture; in memory only when the run writes no files.
    void
    write_now(const std::string &name, const std::string &content) const;
    /// Full path of \p name in the output directory (for writers that stream;
    /// removed again if the run fails). Only for a record that writes files.
    std::string
    path(const std::string &name) const;
    /// The run's plot (docs/plots.md): finish() runs scripts/\p script with
    /// \p inputs (names in the output directory; "summary.json" is the
    /// summary as it is about to be written) and the path of \p png, after
    /// the data files and before summary.json, whose "plot" then holds \p png
    /// or "skipped: <reason>" (Output/Plot = false, no matplotlib, a failing
    /// script: a warning, never a failed run).
    void
    plot(const std::string       &script,
         std::vector<std::string> inputs,
         const std::string       &png);
    /// No plot this time, and why (summary.json "plot": "skipped: \p reason").
    void
    skip_plot(const std::string &reason)
    {
      plot_request = {"", {}, reason};
    }

    double
    elapsed_seconds() const
    {
      return stopwatch.seconds();
    }

    /// Write everything; returns the summary (with "complete": true). Removes
    /// the run's checkpoint.json.
    nlohmann::json
    finish();

    /// Interruption and resume (docs/stability.md). The state of the task's
    /// checkpoint this run continues (--resume), or null.
    const nlohmann::json &
    resumed_state() const
    {
      return resumed;
    }
    /// Whether Output/Checkpoint interval has passed since the last
    /// checkpoint (or the start); false when the interval is 0.
    bool
    checkpoint_due() const;
    /// Write checkpoint.json atomically: the task's \p state (complete
    /// values only: doubles round-trip exactly through JSON), with the scene
    /// file and the effective parameters a resume checks against.
    void
    checkpoint(const nlohmann::json &state);
    /// One rank's share of the checkpoint, for a distributed task whose
    /// ranks cannot meet to write one (the Monte Carlo's timer checkpoints:
    /// every rank its own batches, on its own clock). Rank 0 writes
    /// checkpoint.json, rank r > 0 checkpoint.rank-r.json; a resume reads
    /// them all (resumed_shares()), with one process or several.
    void
    checkpoint_share(const nlohmann::json &state);
    /// When resuming: the states of the other ranks' shares
    /// (checkpoint.rank-*.json of the same task and effective parameters);
    /// empty otherwise.
    const std::vector<nlohmann::json> &
    resumed_shares() const
    {
      return shares;
    }
    /// Entries added to every checkpoint's state from now on (e.g. the
    /// accuracy level a run is at), whoever writes the checkpoint.
    void
    set_checkpoint_context(const nlohmann::json &context)
    {
      checkpoint_context = context;
    }
    /// The run was interrupted: write \p state as the checkpoint, the data
    /// files and summary.json with "complete": false and the signal, keep
    /// them, and throw RunInterrupted. A null \p state: nothing was complete
    /// (summary "interrupted_during" says where), and --resume starts afresh.
    [[noreturn]] void
    finish_interrupted(const nlohmann::json &state);

  private:
    void
    write_outputs(bool draw);
    void
    write_checkpoint(const std::string &name, const nlohmann::json &state);
    /// Draw the requested plot; what summary.json's "plot" says. A plot
    /// killed by a signal sets plot_killed_by.
    std::string
        draw_plot();
    int plot_killed_by = 0;

    struct PlotRequest
    {
      std::string              script; ///< empty: no plot, png says why
      std::vector<std::string> inputs;
      std::string              png;
    };

    const Scene             &scene;
    std::string              output_directory;
    bool                     quiet, progress_enabled, writer;
    bool                     disk; ///< writer and RunOptions::write_files
    RunCapture              *capture;
    bool                     in_memory; ///< !RunOptions::write_files
    nlohmann::json           json;
    nlohmann::json           checkpoint_context = nlohmann::json::object();
    std::vector<std::string> warnings;
    std::vector<std::pair<std::string, std::string>> files;
    Stopwatch                                        stopwatch;
    /// The topmost directory this record created (removed on failure), or empty.
    std::string                      created_directory;
    mutable std::vector<std::string> streamed; ///< names given by path()
    bool                             finished        = false;
    bool                             keep_on_failure = false;
    nlohmann::json                   resumed;
    std::vector<nlohmann::json>      shares;
    PlotRequest plot_request{"", {}, "Task = " + scene.task + " draws no plot"};
    double      checkpoint_interval_s;
    Stopwatch   since_checkpoint;
  };

  /// Run \p scene's task (app/task_registry.h); returns its summary. Throws
  /// RunIncomplete when the task wrote all its outputs but parts of it failed.
  nlohmann::json
  run_scene(const Scene &scene, const RunOptions &options);

  /// A task finished and wrote all its outputs, but some of its parts failed
  /// (a sweep's points): granbath reports what() in one line and exits with
  /// run_incomplete_exit_status.
  class RunIncomplete : public std::runtime_error
  {
  public:
    using std::runtime_error::runtime_error;
  };

  /// Exit status of granbath after a RunIncomplete (1 is bad input, 2 a bad
  /// command line).
  constexpr int run_incomplete_exit_status = 3;

  /// A SIGINT or SIGTERM stopped the run; what was complete is written and
  /// flagged incomplete, with a checkpoint to resume from. granbath exits with
  /// 128 + signal (130, 143): the shell's status of a process killed by that
  /// signal, so scripts and drivers see an interruption, not a failure (1) or
  /// a partly failed sweep (3).
  class RunInterrupted : public std::runtime_error
  {
  public:
    RunInterrupted(const std::string &what, const int signal_number)
        : std::runtime_error(what), signal(signal_number)
    {
    }
    int signal;
  };

  /// The name of checkpoint files in an output directory.
  inline constexpr const char *checkpoint_file_name = "checkpoint.json";

  /// Whether \p name is a rank's share of a checkpoint (RunRecord::checkpoint_share).
  bool
  is_checkpoint_share(const std::string &name);

  /// Read DIR/checkpoint.json for granbath --resume DIR: its scene file (as the
  /// run named it) and its effective parameters. Throws a one-line error when
  /// DIR holds a complete run or no checkpoint.
  nlohmann::json
  read_checkpoint(const std::string &directory);

  /// The scene of \p checkpoint (read_checkpoint()) into \p prm (declared):
  /// its scene file read again (the resumed run then checks that its
  /// effective parameters are the checkpoint's), or, for a scene that had no
  /// file (built in Python), the parameters the checkpoint holds. The
  /// scene's file is the name the run gave it.
  Scene
  checkpoint_scene(dealii::ParameterHandler &prm, const nlohmann::json &checkpoint);

  /// The user-facing one-paragraph message of \p e: a deal.II exception's
  /// text (its multi-line layout folded, no stack trace), else what().
  std::string
  user_message(const std::exception &e);
  /// The summary keys of the scene's own blocks every RunRecord writes
  /// (theory/, physics/), as TaskEntry::quantities patterns.
  std::vector<std::string>
  scene_block_quantities();
} // namespace granbath
