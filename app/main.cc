// granbath: velocity distribution of a heavy intruder in a driven granular gas.
//
//   granbath SCENE.prm [--output DIR]   run a scene
//   granbath --resume DIR               continue an interrupted run
//   granbath --validate SCENE.prm       parse and check only
//   granbath --check SCENE.prm          run, compare with the scene's expectations
//   granbath --record SCENE.prm         run, write the values as the new baseline
//   granbath --print-parameters         every parameter with its documentation
//   granbath --registry                 the registered effects and tasks (JSON)
//
// User errors go to stderr once, without stack traces, and exit with status 1;
// a run that wrote its outputs but some of whose parts failed (sweep points)
// exits with status 3; a run stopped by SIGINT/SIGTERM writes what was
// complete and a checkpoint, and exits with 128 + signal (130, 143).

#include <app/check.h>
#include <app/parallel.h>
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
           "       granbath --registry\n";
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
} // namespace

int
main(int argc, char **argv)
{
  // deal.II would print its own banner for uncaught exceptions in Assert;
  // user errors are caught below and reported once.
  dealii::deal_II_exceptions::disable_abort_on_exception();

  std::vector<std::string> args(argv + 1, argv + argc);
  std::string              scene_file, output, resume;
  bool validate = false, print = false, check = false, record = false;
  for (std::size_t i = 0; i < args.size(); ++i)
  {
    if (args[i] == "--output" && i + 1 < args.size())
      output = args[++i];
    else if (args[i] == "--resume" && i + 1 < args.size())
      resume = args[++i];
    else if (args[i] == "--validate")
      validate = true;
    else if (args[i] == "--check")
      check = true;
    else if (args[i] == "--record")
      record = true;
    else if (args[i] == "--print-parameters")
      print = true;
    else if (args[i] == "--registry")
      return print_registry();
    else if (args[i] == "--help" || args[i] == "-h")
      return usage(std::cout, 0);
    else if (!args[i].empty() && args[i][0] == '-')
    {
      std::cerr << "granbath: error: unknown option '" << args[i] << "'\n";
      return usage(std::cerr, 2);
    }
    else if (scene_file.empty())
      scene_file = args[i];
    else
      return usage(std::cerr, 2);
  }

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
  if (print)
  {
    prm.print_parameters(std::cout, dealii::ParameterHandler::PRM);
    return 0;
  }
  if (!resume.empty() &&
      (!scene_file.empty() || !output.empty() || validate || check || record))
    return usage(std::cerr, 2);
  if ((scene_file.empty() && resume.empty()) || (check && record))
    return usage(std::cerr, 2);

  try
  {
    // --resume DIR: the scene the checkpoint names, read again (the run checks
    // that its effective parameters are the checkpoint's).
    std::string read_from = scene_file;
    if (!resume.empty())
    {
      const nlohmann::json checkpoint = granbath::read_checkpoint(resume);
      scene_file                      = checkpoint["scene_file"].get<std::string>();
      read_from = checkpoint.value("scene_file_absolute", scene_file);
    }
    granbath::Scene scene = granbath::read_scene(prm, read_from);
    scene.file            = scene_file;
    if (root)
      for (const auto &w : scene.warnings)
        std::cerr << "granbath: warning: " << w << "\n";
    if (validate)
    {
      std::cout << "granbath: " << scene_file << " is valid; effects:";
      for (const auto &e : scene.active_effects())
        std::cout << ' ' << e;
      std::cout << "\n";
      return 0;
    }
    // --check and --record: the scene's regression checks (app/check.h).
    if (check || record)
    {
      AssertThrow(!scene.expectations.empty(),
                  dealii::ExcMessage(
                      std::string(check ? "--check" : "--record") +
                      ": the scene has no expectations; add subsection "
                      "Expectations with set Checks = QUANTITY = EXPECTED +- "
                      "TOLERANCE, ... (docs/accuracy.md, \"Regression checks\")"));
      if (record)
        granbath::check_recordable(scene_file);
    }
    granbath::RunOptions options;
    options.output_directory = resume.empty() ? output : resume;
    options.resume           = !resume.empty();
    options.distributed      = granbath::n_ranks() > 1;
    options.writer           = root;
    running                  = true;
    const auto summary       = granbath::run_scene(scene, options);
    if ((check || record) && root)
    {
      const auto results = granbath::evaluate_expectations(scene.expectations, summary);
      if (record)
      {
        granbath::record_expectations(scene_file, results);
        std::cout << "granbath: recorded " << results.size() << " values into "
                  << scene_file << " (tolerances kept)\n";
        return 0;
      }
      granbath::print_check_table(results, std::cout);
      if (std::any_of(
              results.begin(), results.end(), [](const auto &r) { return !r.pass; }))
        return 1;
    }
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
                   << (scene_file.empty() ? resume : scene_file) << ": "
                   << granbath::user_message(e) << "\n";
    return exit_status(1);
  }
  catch (...)
  {
    error_stream() << "granbath: error in " << scene_file
                   << ": an unknown exception stopped the run\n";
    return exit_status(1);
  }
  return 0;
}
