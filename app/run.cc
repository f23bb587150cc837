#include "run.h"

#include <app/output.h>
#include <app/parallel.h>
#include <app/provenance.h>
#include <app/task_registry.h>
#include <kernels/gaussian_closure.h>
#include <kernels/interrupt.h>
#include <kernels/text.h>

#include <deal.II/base/exceptions.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <vector>

namespace granbath
{
  namespace
  {
    /// The Gaussian closure's T_tr and temperature relaxation rate (1/time
    /// and per relaxation time M/Gamma; docs/theory.md), null for a moving gas.
    nlohmann::json
    gaussian_closure_summary(const Scene &scene)
    {
      const auto &p = scene.physics;
      for (const double u : p.gas_mean_velocity)
        if (u != 0)
          return nullptr;
      const auto c = kernels::gaussian_closure(
          p, scene.gas_state(), scene.bath, scene.gas_model != "none");
      return {{"T_tr", c.T_tr},
              {"temperature_rate", c.temperature_rate},
              {"temperature_rate_per_relaxation_time",
               c.temperature_rate * scene.reference_theory().relaxation_time()}};
    }
  } // namespace

  nlohmann::json
  theory_summary(const Scene &scene)
  {
    const auto  gas    = scene.gas_state();
    const auto  theory = scene.reference_theory();
    const auto &p      = scene.physics;
    return {{"T_g", gas.T_g},
            {"chi", gas.chi},
            {"g2", gas.g2},
            {"omega0", theory.omega0},
            {"gamma_g", theory.gamma_g},
            {"gamma_b", theory.gamma_b},
            {"Gamma", theory.Gamma},
            {"T_g_prime", theory.T_g_prime},
            {"T_tr", theory.T_tr},
            {"D_tr", theory.D_tr},
            {"relaxation_time", theory.relaxation_time()},
            // Gamma/M: the decay rate of C(t), to set beside the measured one.
            {"decay_rate", 1 / theory.relaxation_time()},
            {"omega",
             scene.gas_model == "none"
                 ? 0.0
                 : gas.chi * std::sqrt(2 * M_PI) *
                       std::sqrt(gas.T_g / p.gas_mass + theory.T_tr / p.intruder_mass)},
            {"mean_velocity", theory.mean_velocity},
            {"gaussian_closure", gaussian_closure_summary(scene)}};
  }

  nlohmann::json
  physics_summary(const Scene &scene)
  {
    const auto &p = scene.physics;
    return {{"d", p.dimension},
            {"M", p.intruder_mass},
            {"m", p.gas_mass},
            {"R", p.intruder_radius},
            {"r", p.gas_radius},
            {"alpha", p.restitution},
            {"phi", p.packing_fraction},
            {"T_b", p.bath_temperature},
            {"gamma_b", p.bath_drag},
            {"u",
             std::vector<double>(p.gas_mean_velocity.begin(),
                                 p.gas_mean_velocity.begin() + p.dimension)},
            {"enskog", p.enskog_correction},
            {"bath", scene.bath},
            {"gas_model", scene.gas_model}};
  }

  nlohmann::json
  number_or_null(const double x)
  {
    return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
  }

  namespace
  {
    std::string
    effective_parameters(const Scene &scene)
    {
      std::ostringstream text;
      scene.parameters->print_parameters(text, dealii::ParameterHandler::ShortPRM);
      return text.str();
    }

    std::string
    signal_name(const int signal)
    {
      return signal == SIGINT    ? "SIGINT"
             : signal == SIGTERM ? "SIGTERM"
                                 : "signal " + std::to_string(signal);
    }
  } // namespace

  nlohmann::json
  read_checkpoint(const std::string &directory)
  {
    namespace fs = std::filesystem;
    const fs::path dir(directory);
    AssertThrow(fs::is_directory(dir),
                dealii::ExcMessage("--resume " + directory +
                                   ": no such directory; give the output directory "
                                   "of an interrupted run"));
    std::ifstream in(dir / checkpoint_file_name);
    if (!in)
    {
      std::ifstream summary(dir / "summary.json");
      bool          complete = false;
      try
      {
        complete = summary && nlohmann::json::parse(summary).value("complete", true);
      }
      catch (const nlohmann::json::exception &)
      {
      }
      AssertThrow(!complete,
                  dealii::ExcMessage("--resume " + directory +
                                     ": the run there is complete (summary.json), "
                                     "nothing to resume; run the scene again to "
                                     "recompute it"));
      AssertThrow(
          false,
          dealii::ExcMessage(
              "--resume " + directory + ": no " + checkpoint_file_name +
              " there, so it is not an interrupted granbath run (evolve, "
              "stationary, monte-carlo and compare write one on SIGINT/SIGTERM, "
              "and all but stationary every Output/Checkpoint interval; a sweep "
              "continues when its scene is run again)"));
    }
    nlohmann::json j;
    try
    {
      j = nlohmann::json::parse(in);
    }
    catch (const nlohmann::json::exception &)
    {
    }
    AssertThrow(j.is_object() && j.contains("scene_file") && j.contains("parameters") &&
                    j.contains("state"),
                dealii::ExcMessage("--resume " + directory + ": " +
                                   checkpoint_file_name +
                                   " is not a granbath checkpoint (damaged?); run "
                                   "the scene again"));
    return j;
  }

  Scene
  checkpoint_scene(dealii::ParameterHandler &prm, const nlohmann::json &checkpoint)
  {
    const std::string file = checkpoint["scene_file"].get<std::string>();
    if (!file.empty())
    {
      Scene scene = read_scene(prm, checkpoint.value("scene_file_absolute", file));
      scene.file  = file;
      return scene;
    }
    prm.parse_input_from_string(checkpoint["parameters"].get<std::string>());
    Scene scene        = parse_scene(prm);
    scene.expectations = parse_expectations(prm, scene.task);
    scene.recorded_by  = parse_recorded_by(prm);
    return scene;
  }

  RunRecord::RunRecord(const Scene &scene_, const RunOptions &options)
      : scene(scene_), quiet(options.quiet || !options.writer),
        progress_enabled(scene_.output.progress && !options.quiet && options.writer),
        writer(options.writer), disk(options.writer && options.write_files),
        capture(options.capture), in_memory(!options.write_files),
        checkpoint_interval_s(60 * scene_.output.checkpoint_interval_minutes)
  {
    if (in_memory && capture == nullptr)
      throw std::logic_error("a run that writes no files needs a capture");
    AssertThrow(!(in_memory && options.resume),
                dealii::ExcMessage("a resume continues the checkpoint in an output "
                                   "directory: give the run its directory"));
    const bool from_command_line = !options.output_directory.empty();
    output_directory =
        from_command_line ? options.output_directory : scene.output.directory;
    // The topmost directory that does not exist yet is ours to remove if the
    // run fails.
    namespace fs = std::filesystem;
    std::error_code ec;
    for (fs::path d = fs::absolute(output_directory, ec).lexically_normal();
         disk && !d.empty() && !fs::exists(d, ec);
         d = d.parent_path())
    {
      created_directory = d.string();
      if (d == d.parent_path())
        break;
    }
    if (disk)
      prepare_output_directory(output_directory,
                               from_command_line ? "--output" : "Output/Directory");
    if (options.resume)
    {
      const nlohmann::json j = read_checkpoint(output_directory);
      AssertThrow(j.value("task", "") == scene.task &&
                      j["parameters"].get<std::string>() == effective_parameters(scene),
                  dealii::ExcMessage(
                      "--resume " + output_directory + ": the scene " + scene.file +
                      " has changed since the checkpoint (its effective parameters "
                      "differ); restore it or run it afresh"));
      resumed = j["state"];
      // The other ranks' shares of a distributed run's timer checkpoints.
      namespace fs = std::filesystem;
      for (const auto &e : fs::directory_iterator(output_directory, ec))
      {
        if (!is_checkpoint_share(e.path().filename().string()))
          continue;
        nlohmann::json share;
        try
        {
          std::ifstream in(e.path());
          share = nlohmann::json::parse(in);
        }
        catch (const nlohmann::json::exception &)
        {
        }
        if (share.is_object() && share.value("task", "") == scene.task &&
            share.value("parameters", "") == j["parameters"].get<std::string>() &&
            share.contains("state"))
          shares.push_back(share["state"]);
        else if (writer)
          std::cerr << "granbath: warning: --resume " << output_directory
                    << ": ignoring " << e.path().filename().string()
                    << " (not a share of this run's checkpoint)\n";
      }
    }
    json["scene"]   = scene.file;
    json["task"]    = scene.task;
    json["physics"] = physics_summary(scene);
    json["theory"]  = theory_summary(scene);
    // What made the result: a stored summary (a baseline) says it itself.
    json["provenance"] = provenance_summary();
  }

  RunRecord::~RunRecord()
  {
    if (finished || keep_on_failure || !disk)
      return;
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!created_directory.empty())
      fs::remove_all(created_directory, ec);
    else
    {
      for (const auto &name : streamed)
      {
        fs::remove(path(name), ec);
        fs::remove(path(name) + ".tmp", ec);
      }
      for (const auto &f : files)
        fs::remove(path(f.first) + ".tmp", ec);
    }
  }

  void
  RunRecord::banner(const std::string &what) const
  {
    if (!quiet)
      std::cout << "granbath: scene "
                << (scene.file.empty() ? "(in memory)" : scene.file) << ", task "
                << scene.task << what << "\n"
                << std::flush;
  }

  void
  RunRecord::warn(const std::string &warning)
  {
    warnings.push_back(warning);
    if (writer)
      std::cerr << "granbath: warning: " << warning << "\n";
  }

  void
  RunRecord::add_file(const std::string &name, std::string content)
  {
    files.emplace_back(name, std::move(content));
  }

  std::string
  RunRecord::place(const std::string &name) const
  {
    if (in_memory)
      return name.empty() ? "the result (in memory; nothing is written)"
                          : "the result's " + name + " (in memory)";
    return name.empty() ? output_directory
                        : (std::filesystem::path(output_directory) / name).string();
  }

  void
  RunRecord::add_memory_file(const std::string &name, std::string content)
  {
    if (capture != nullptr)
      capture->files[name] = std::move(content);
  }

  void
  RunRecord::write_now(const std::string &name, const std::string &content) const
  {
    if (disk)
      write_file_atomically(path(name), content);
    if (capture != nullptr)
      capture->files[name] = content;
  }

  std::string
  RunRecord::path(const std::string &name) const
  {
    if (in_memory)
      throw std::logic_error("the run writes no files, so " + name +
                             " has no path: write it with write_now or add_file");
    if (std::find(streamed.begin(), streamed.end(), name) == streamed.end())
      streamed.push_back(name);
    return (std::filesystem::path(output_directory) / name).string();
  }

  void
  RunRecord::plot(const std::string       &script,
                  std::vector<std::string> inputs,
                  const std::string       &png)
  {
    plot_request = {script, std::move(inputs), png};
  }

  std::string
  RunRecord::draw_plot()
  {
    const PlotRequest &r = plot_request;
    if (r.script.empty())
      return "skipped: " + r.png;
    if (!scene.output.plot)
      return "skipped: Output/Plot = false";
    // The scripts read the summary as it will be written (theory, measured
    // values); summary.json itself comes last, so they get a copy.
    const std::string        summary_copy = path(".summary-for-plot.json");
    std::vector<std::string> inputs;
    for (const auto &name : r.inputs)
      inputs.push_back(name == "summary.json" ? summary_copy : path(name));
    json["plot"] = r.png;
    if (std::find(r.inputs.begin(), r.inputs.end(), "summary.json") != r.inputs.end())
      write_file_atomically(summary_copy, json.dump(2) + "\n");
    const PlotOutcome outcome = run_plot_script(r.script, inputs, path(r.png));
    std::error_code   ec;
    std::filesystem::remove(summary_copy, ec);
    if (outcome.failure.empty())
      return r.png;
    std::filesystem::remove(path(r.png), ec);
    if (outcome.killed_by != 0)
      plot_killed_by = outcome.killed_by;
    else
      warn("no " + r.png + ": " + outcome.failure);
    return "skipped: " + outcome.failure;
  }

  bool
  RunRecord::checkpoint_due() const
  {
    return checkpoint_interval_s > 0 &&
           since_checkpoint.seconds() >= checkpoint_interval_s;
  }

  namespace
  {
    /// checkpoint.rank-R.json: rank R's share (RunRecord::checkpoint_share).
    std::string
    share_file_name(const unsigned int r)
    {
      return "checkpoint.rank-" + std::to_string(r) + ".json";
    }
  } // namespace

  bool
  is_checkpoint_share(const std::string &name)
  {
    static const std::regex share(R"(checkpoint\.rank-[0-9]+\.json)");
    return std::regex_match(name, share);
  }

  void
  RunRecord::checkpoint(const nlohmann::json &state)
  {
    if (disk)
      write_checkpoint(checkpoint_file_name, state);
  }

  void
  RunRecord::checkpoint_share(const nlohmann::json &state)
  {
    if (in_memory)
      return;
    write_checkpoint(
        writer ? std::string(checkpoint_file_name) : share_file_name(rank()), state);
  }

  void
  RunRecord::write_checkpoint(const std::string &name, const nlohmann::json &state)
  {
    nlohmann::json j = {
        {"task", scene.task},
        {"scene_file", scene.file},
        // A scene without a file (built in Python) resumes from "parameters".
        {"scene_file_absolute",
         scene.file.empty() ? std::string()
                            : std::filesystem::absolute(scene.file).string()},
        {"parameters", effective_parameters(scene)},
        {"state", state}};
    if (j["state"].is_object())
      j["state"].update(checkpoint_context);
    write_file_atomically((std::filesystem::path(output_directory) / name).string(),
                          j.dump() + "\n");
    since_checkpoint.restart();
  }

  void
  RunRecord::finish_interrupted(const nlohmann::json &state)
  {
    checkpoint(state);
    const int signal    = interrupt_signal();
    json["complete"]    = false;
    json["interrupted"] = signal_name(signal);
    write_outputs(false);
    if (in_memory)
      throw RunInterrupted("interrupted by " + signal_name(signal) +
                               "; the run wrote no files, so nothing is kept to "
                               "resume (give it an output directory for that)",
                           signal);
    if (state.is_null())
      throw RunInterrupted(
          "interrupted by " + signal_name(signal) + " during " +
              json.value("interrupted_during", std::string("the run")) +
              ", before any part of the run was complete (" + output_directory +
              "/summary.json \"complete\": false); granbath --resume " +
              output_directory + " runs it again",
          signal);
    throw RunInterrupted("interrupted by " + signal_name(signal) +
                             "; what was complete is in " + output_directory +
                             " (summary.json \"complete\": false); continue with "
                             "granbath --resume " +
                             output_directory,
                         signal);
  }

  nlohmann::json
  RunRecord::finish()
  {
    json["complete"] = true;
    write_outputs(true);
    std::error_code ec;
    if (disk)
    {
      namespace fs = std::filesystem;
      fs::remove(fs::path(output_directory) / checkpoint_file_name, ec);
      for (const auto &e : fs::directory_iterator(output_directory, ec))
        if (is_checkpoint_share(e.path().filename().string()))
          fs::remove(e.path(), ec);
    }
    return json;
  }

  void
  RunRecord::write_outputs(const bool draw)
  {
    if (!writer) // another rank writes
    {
      finished = true;
      return;
    }
    std::ostringstream prm_text;
    scene.parameters->print_parameters(prm_text, dealii::ParameterHandler::ShortPRM);
    if (capture != nullptr)
    {
      for (const auto &f : files)
        capture->files[f.first] = f.second;
      capture->files["parameters.prm"] = prm_text.str();
    }
    if (disk)
    {
      for (const auto &f : files)
        write_file_atomically(path(f.first), f.second);
      write_file_atomically(path("parameters.prm"), prm_text.str());
    }
    // The plot after the data files it draws, before summary.json.
    json["plot"] = !disk  ? "skipped: the run writes no files"
                   : draw ? draw_plot()
                          : "skipped: the run is incomplete";
    // What stopped the run: the signal it received, else the one that
    // killed its plot.
    const int stop_signal = interrupt_requested() ? interrupt_signal() : plot_killed_by;
    if (plot_killed_by != 0)
    {
      // A launcher stopping every process (mpirun's SIGKILL after it
      // forwarded SIGTERM) killed the plot: the run is interrupted, not
      // complete without its plot, so a sweep recomputes the point and
      // --resume runs it again (from the last checkpoint, else afresh).
      json["complete"]           = false;
      json["interrupted"]        = signal_name(stop_signal);
      json["interrupted_during"] = "the plot";
      json["plot"]               = "skipped: the run is incomplete";
      if (!std::filesystem::exists(path(checkpoint_file_name)))
        checkpoint(nullptr);
    }
    std::vector<std::string> all = scene.warnings;
    all.insert(all.end(), warnings.begin(), warnings.end());
    json["warnings"]    = all;
    json["wall_time_s"] = stopwatch.seconds();
    if (disk)
      write_file_atomically(path("summary.json"), json.dump(2) + "\n");
    if (capture != nullptr)
      capture->summary = json;
    finished = true;
    if (plot_killed_by != 0)
      throw RunInterrupted("interrupted by " + signal_name(stop_signal) +
                               " while drawing the plot; the data files in " +
                               output_directory +
                               " are written (summary.json \"complete\": false); "
                               "granbath --resume " +
                               output_directory + " runs it again",
                           stop_signal);
  }

  nlohmann::json
  run_scene(const Scene &scene, const RunOptions &options)
  {
    const TaskEntry &task = find_task(scene.task);
    if (!options.distributed || task.parallel)
      return task.run(scene, options);
    // A serial task: rank 0 runs it, the others wait for it (so that the
    // launcher sees every rank end together).
    nlohmann::json summary;
    if (rank() == 0)
    {
      RunOptions serial  = options;
      serial.distributed = false;
      serial.writer      = true;
      use_all_cores(); // the others sleep: the serial run's threads, bitwise
      summary = task.run(scene, serial);
    }
    barrier();
    return summary;
  }

  std::string
  user_message(const std::exception &e)
  {
    // Messages may echo the scene's bytes (a garbage line): keep them one
    // printable line.
    const auto *deal = dynamic_cast<const dealii::ExceptionBase *>(&e);
    if (deal == nullptr)
      return printable(e.what());
    std::ostringstream s;
    deal->print_info(s);
    const std::string m = s.str();
    // deal.II indents its messages over several lines: fold them into one
    // paragraph.
    std::string folded = collapse_blanks(m);
    if (folded.empty())
      return printable(e.what());
    // A library's long explanation (UMFPACK's runs to 1,500 characters) is
    // not for the user: keep its first sentence, the key phrase.
    if (folded.size() > 300)
    {
      const auto end = folded.find(". ");
      if (end != std::string::npos && end < 300)
        folded = folded.substr(0, end + 1) + " (a library error: the scene is "
                                             "probably numerically meaningless; "
                                             "see docs/stability.md)";
    }
    return printable(folded);
  }
  std::vector<std::string>
  scene_block_quantities()
  {
    return {"theory/*", "physics/*", "theory/*/*", "physics/*/*"};
  }
} // namespace granbath
