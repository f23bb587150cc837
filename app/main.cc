// granbath: velocity distribution of a heavy intruder in a driven granular gas.
//
//   granbath SCENE.prm [--output DIR]   run a scene
//   granbath --resume DIR               continue an interrupted run
//   granbath --validate SCENE.prm       parse and check only
//   granbath --check SCENE.prm          run, compare with the scene's expectations
//   granbath --record SCENE.prm         run, write the values as the new baseline
//   granbath --print-parameters         every parameter with its documentation
//   granbath --registry                 the registered effects and tasks (JSON)
//   granbath --version                  version, commit, build type, libraries
//
// User errors go to stderr once, without stack traces, and exit with status 1;
// a run that wrote its outputs but some of whose parts failed (sweep points)
// exits with status 3; a run stopped by SIGINT/SIGTERM writes what was
// complete and a checkpoint, and exits with 128 + signal (130, 143).

#include <app/check.h>
#include <app/parallel.h>
#include <app/provenance.h>
#include <app/run.h>
#include <app/scene.h>
#include <app/task_registry.h>
#include <solver/effect_registry.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/parameter_handler.h>

#include <algorithm>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace
{
  int
  usage(std::ostream &out, const int status)
  {
    out << "usage: granbath SCENE.prm [--output DIR]\n"
           "       granbath --resume DIR\n"
           "       granbath --validate SCENE.prm\n"
           "       granbath --check SCENE.prm [--output DIR]\n"
           "       granbath --record SCENE.prm [--output DIR]\n"
           "       granbath --print-parameters\n"
           "       granbath --registry\n"
           "       granbath --version\n";
    return status;
  }

  /// The registries as JSON: what tests and scripts may rely on instead of
  /// copies of the lists.
  int
  print_registry()
  {
    nlohmann::json gas_models = nlohmann::json::array(),
                   tasks      = nlohmann::json::array();
    for (const auto &e : granbath::effect_registry())
      if (e.slot == granbath::EffectSlot::gas_model)
        gas_models.push_back(e.name);
    for (const auto &t : granbath::task_registry())
      tasks.push_back(t.name);
    const nlohmann::json j = {{"gas_models", gas_models},
                              {"physics_gas_models", granbath::physics_gas_models()},
                              {"tasks", tasks}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  /// The command line.
  struct Arguments
  {
    std::string scene_file, output, resume;
    bool        validate = false, print = false, check = false, record = false;
  };

  /// \p args into \p a; the exit status if the command line ends the program
  /// already (--registry, --version, --help, an unknown option), else -1.
  int
  parse_arguments(const std::vector<std::string> &args, Arguments &a)
  {
    for (std::size_t i = 0; i < args.size(); ++i)
    {
      if (args[i] == "--output" && i + 1 < args.size())
        a.output = args[++i];
      else if (args[i] == "--resume" && i + 1 < args.size())
        a.resume = args[++i];
      else if (args[i] == "--validate")
        a.validate = true;
      else if (args[i] == "--check")
        a.check = true;
      else if (args[i] == "--record")
        a.record = true;
      else if (args[i] == "--print-parameters")
        a.print = true;
      else if (args[i] == "--registry")
        return print_registry();
      else if (args[i] == "--version")
      {
        granbath::print_version(std::cout);
        return 0;
      }
      else if (args[i] == "--help" || args[i] == "-h")
        return usage(std::cout, 0);
      else if (!args[i].empty() && args[i][0] == '-')
      {
        std::cerr << "granbath: error: unknown option '" << args[i] << "'\n";
        return usage(std::cerr, 2);
      }
      else if (a.scene_file.empty())
        a.scene_file = args[i];
      else
        return usage(std::cerr, 2);
    }
    return -1;
  }

  /// --check and --record after the run: the scene's regression checks
  /// (app/check.h) evaluated, printed or written into the scene file.
  int
  check_or_record(const Arguments       &a,
                  const granbath::Scene &scene,
                  const nlohmann::json  &summary)
  {
    const auto results = granbath::evaluate_expectations(scene.expectations, summary);
    if (a.record)
    {
      granbath::record_expectations(
          a.scene_file, results, granbath::build_description());
      std::cout << "granbath: recorded " << results.size() << " values into "
                << a.scene_file << " (tolerances kept)\n";
      return 0;
    }
    const std::string note =
        granbath::recorded_by_note(scene.recorded_by, granbath::build_description());
    if (!note.empty())
      std::cout << note << "\n";
    granbath::print_check_table(results, std::cout);
    if (std::any_of(
            results.begin(), results.end(), [](const auto &r) { return !r.pass; }))
      return 1;
    return 0;
  }

  /// The command: read the scene (for --resume the one the checkpoint
  /// names), then validate it or run it. \p running is set once the ranks
  /// are past the checks they all share.
  int
  run_command(Arguments                &a,
              dealii::ParameterHandler &prm,
              const bool                root,
              bool                     &running)
  {
    // --resume DIR: the scene the checkpoint names, read again (the run checks
    // that its effective parameters are the checkpoint's).
    granbath::Scene scene;
    if (!a.resume.empty())
    {
      scene = granbath::checkpoint_scene(prm, granbath::read_checkpoint(a.resume));
      a.scene_file = scene.file;
    }
    else
    {
      scene      = granbath::read_scene(prm, a.scene_file);
      scene.file = a.scene_file;
    }
    if (root)
      for (const auto &w : scene.warnings)
        std::cerr << "granbath: warning: " << w << "\n";
    if (a.validate)
    {
      std::cout << "granbath: " << a.scene_file << " is valid; effects:";
      for (const auto &e : scene.active_effects())
        std::cout << ' ' << e;
      std::cout << "\n";
      return 0;
    }
    if (a.check || a.record)
    {
      AssertThrow(!scene.expectations.empty(),
                  dealii::ExcMessage(
                      std::string(a.check ? "--check" : "--record") +
                      ": the scene has no expectations; add subsection "
                      "Expectations with set Checks = QUANTITY = EXPECTED +- "
                      "TOLERANCE, ... (docs/accuracy.md, \"Regression checks\")"));
      if (a.record)
        granbath::check_recordable(a.scene_file);
    }
    granbath::RunOptions options;
    options.output_directory = a.resume.empty() ? a.output : a.resume;
    options.resume           = !a.resume.empty();
    options.distributed      = granbath::n_ranks() > 1;
    options.writer           = root;
    running                  = true;
    const auto summary       = granbath::run_scene(scene, options);
    if ((a.check || a.record) && root)
      return check_or_record(a, scene, summary);
    return 0;
  }
} // namespace

int
main(int argc, char **argv)
{
  // deal.II would print its own banner for uncaught exceptions in Assert;
  // user errors are caught below and reported once.
  dealii::deal_II_exceptions::disable_abort_on_exception();
  // What --version and every summary.json name as this build's commit.
  granbath::set_build_commit(granbath::executable_commit());

  Arguments a;
  if (const int status =
          parse_arguments(std::vector<std::string>(argv + 1, argv + argc), a);
      status >= 0)
    return status;

  // MPI when mpirun started us (app/parallel.h); rank 0 writes and talks.
  const granbath::Parallel parallel;
  const bool               root    = granbath::rank() == 0;
  bool                     running = false; // past the checks every rank shares
  // An error in the run on one rank may leave the others waiting in a
  // collective call: stop them all.
  const auto exit_status = [&](const int status)
  {
    if (running && status != 0 && granbath::n_ranks() > 1)
      granbath::abort_all(status);
    return status;
  };
  // Each rank reads the same scene, so the errors before the run are the
  // same on every rank: rank 0 alone says them; errors in the run say which
  // rank.
  const auto error_stream = [&]() -> std::ostream &
  {
    static std::ostringstream discard;
    if (root)
      return std::cerr;
    if (!running)
      return discard;
    std::cerr << "[rank " << granbath::rank() << "] ";
    return std::cerr;
  };

  dealii::ParameterHandler prm;
  granbath::declare_scene_parameters(prm);
  if (a.print)
  {
    prm.print_parameters(std::cout, dealii::ParameterHandler::PRM);
    return 0;
  }
  if (!a.resume.empty() &&
      (!a.scene_file.empty() || !a.output.empty() || a.validate || a.check || a.record))
    return usage(std::cerr, 2);
  if ((a.scene_file.empty() && a.resume.empty()) || (a.check && a.record))
    return usage(std::cerr, 2);

  try
  {
    return run_command(a, prm, root, running);
  }
  catch (const granbath::RunInterrupted &e)
  {
    // Rank 0 has written what was complete. The ranks a launcher signalled
    // together (every rank of a shared Monte Carlo stops after the same
    // exchange) end MPI cleanly; a rank still in a collective call of the
    // run (a sweep's rank that finished its points) is aborted after a wait.
    if (root)
      std::cerr << "granbath: " << e.what() << "\n";
    if (granbath::n_ranks() > 1 && !granbath::all_arrive_within(10))
      granbath::abort_all(128 + e.signal);
    return 128 + e.signal;
  }
  catch (const granbath::RunIncomplete &e)
  {
    if (root)
      std::cerr << "granbath: " << e.what() << "\n";
    return granbath::run_incomplete_exit_status;
  }
  catch (const std::exception &e)
  {
    error_stream() << "granbath: error in "
                   << (a.scene_file.empty() ? a.resume : a.scene_file) << ": "
                   << granbath::user_message(e) << "\n";
    return exit_status(1);
  }
  catch (...)
  {
    error_stream() << "granbath: error in " << a.scene_file
                   << ": an unknown exception stopped the run\n";
    return exit_status(1);
  }
  return 0;
}
