// Task = monte-carlo: the master-equation Monte Carlo of the scene
// (app/monte_carlo_scene.h): summary.json, autocorrelation.csv, histogram.csv.

#include <app/monte_carlo_scene.h>
#include <app/parallel.h>
#include <app/tasks/tasks.h>
#include <kernels/interrupt.h>
#include <solver/effect_registry.h>

#include <iomanip>
#include <iostream>

namespace granbath::tasks
{
  namespace
  {
    void
    announce(const RunRecord             &record,
             const Scene                 &scene,
             const monte_carlo::Settings &settings)
    {
      record.banner(" (master-equation Monte Carlo, no truncation)");
      if (!record.talk())
        return;
      const auto gas = scene.gas_state();
      for (const auto &s : monte_carlo_effect_summaries(scene))
        std::cout << "  " << s << "\n";
      std::cout << "  gas: n = " << gas.n << ", g2 = " << gas.g2
                << ", chi = " << gas.chi << ", T_g = " << gas.T_g << "\n"
                << "  " << settings.n_walkers << " walkers in " << settings.n_batches
                << " batches, burn-in " << settings.burn_in_relaxation_times << " and "
                << settings.measurement_relaxation_times
                << " measured relaxation times of " << monte_carlo_time_unit(scene)
                << " time units\n"
                << std::flush;
    }

    void
    report(const RunRecord           &record,
           const Scene               &scene,
           const monte_carlo::Result &result)
    {
      if (!record.talk())
        return;
      const auto theory = scene.reference_theory();
      std::cout << std::setprecision(6) << "granbath: T_tr = " << result.T_tr.value
                << " +- " << result.T_tr.error << " (Langevin theory " << theory.T_tr
                << "), a2 = " << result.a2.value << " +- " << result.a2.error
                << ", D_tr = " << result.D_tr.value << " +- " << result.D_tr.error
                << " (Langevin " << theory.D_tr << "), " << result.collisions
                << " collisions, " << std::setprecision(3)
                << result.collisions_per_second << " per second, "
                << result.bound_violations << " bound violations, "
                << result.wall_seconds << " s; results in " << record.place() << "\n";
    }

    /// A run shared among the ranks (docs/parallel.md): batches round-robin
    /// (monte_carlo_settings divides the threads of a machine), the batch sums
    /// exchanged by an all-gather. The ranks cannot meet for a timer
    /// checkpoint, so each writes its own batches on its own clock
    /// (RunRecord::checkpoint_share); a resume gathers the shares. A signal
    /// checkpoints every rank's batches in checkpoint.json.
    void
    share_among_ranks(RunRecord &record, monte_carlo::Settings &settings)
    {
      settings.part     = rank();
      settings.n_parts  = n_ranks();
      settings.exchange = [](const nlohmann::json &mine)
      {
        nlohmann::json all = nlohmann::json::object();
        for (const auto &text : all_gather(mine.dump()))
          all.update(nlohmann::json::parse(text));
        return all;
      };
      settings.checkpoint = [&record](const nlohmann::json &batches) {
        record.checkpoint_share({{"batches", batches}});
      };
    }

    nlohmann::json
    run(const Scene &scene, const RunOptions &options)
    {
      // Settings first: a bad value must fail before anything is created.
      monte_carlo::Settings settings = monte_carlo_settings(scene);
      install_interrupt_handlers();
      RunRecord record(scene, options);
      settings.progress = record.progress();
      set_checkpoints(record, scene, settings);
      if (options.distributed)
        share_among_ranks(record, settings);
      announce(record, scene, settings);
      const monte_carlo::Result result = run_scene_monte_carlo(scene, settings);
      record.summary().update(monte_carlo_summary(scene, result));
      if (options.distributed)
        record.summary()["mpi_ranks"] = n_ranks();
      if (options.writer)
      {
        record.add_file("autocorrelation.csv",
                        monte_carlo::autocorrelation_csv(result));
        record.add_file("histogram.csv", monte_carlo::histogram_csv(result));
      }
      record.plot("plot_monte_carlo.py",
                  {"summary.json", "histogram.csv", "autocorrelation.csv"},
                  "monte_carlo.png");
      if (!result.complete) // the batches done, with their error bars
        record.finish_interrupted({{"batches", result.batches_state}});
      const auto summary = record.finish();
      report(record, scene, result);
      return summary;
    }
  } // namespace

  TaskEntry
  monte_carlo()
  {
    TaskEntry t;
    t.name               = "monte-carlo";
    t.description        = "samples the exact master equation (subsection Monte Carlo; "
                           "docs/monte_carlo.md)";
    t.declare_parameters = declare_monte_carlo_parameters;
    t.validate           = [](Scene &s)
    {
      validate_monte_carlo_scene(s);
      for (const auto *section :
           {"Time stepping", "Initial condition", "Mesh", "Discretization"})
        warn_if_set(s, {section}, "Task = monte-carlo uses no FE discretisation");
      for (const auto &e : effect_registry())
        if (!e.subsection.empty() && s.gas_model == e.name)
          warn_if_set(s,
                      {"Effects", e.subsection},
                      "Task = monte-carlo samples the exact collision process");
    };
    t.dimensions     = {2, 3};
    t.builds_effects = false;
    t.parallel       = true;
    t.run            = run;
    t.quantities     = []
    {
      auto patterns = scene_block_quantities();
      for (const auto &q : monte_carlo_quantities())
        patterns.push_back(q);
      return patterns;
    };
    return t;
  }
} // namespace granbath::tasks
