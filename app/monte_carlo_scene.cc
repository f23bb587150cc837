#include "monte_carlo_scene.h"

#include <app/parallel.h>
#include <app/run.h>
#include <solver/effect_registry.h>
#include <solver/resources.h>

#include <deal.II/base/exceptions.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace granbath
{
  using dealii::ExcMessage;
  using dealii::Patterns::Double;
  using dealii::Patterns::Integer;

  void
  declare_monte_carlo_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Monte Carlo");
    {
      prm.declare_entry("Walkers",
                        "4000",
                        Integer(20),
                        "Number of independent walkers (intruders), each an exact "
                        "realisation of the master equation. At least 'Batches'.");
      prm.declare_entry("Seed",
                        "1",
                        Integer(0),
                        "Seed of the random streams; walker w draws from stream "
                        "(seed, w), so results do not depend on the thread count.");
      prm.declare_entry("Random engine",
                        "auto",
                        dealii::Patterns::Selection("auto|ars|philox|mt19937"),
                        "Generator of the walkers' streams. 'ars' (Random123 ARS-7 "
                        "on AES-NI, the fastest) and 'philox' (Random123 "
                        "Philox4x64-10, any CPU) run the lock-step engine; "
                        "'mt19937' (std::mt19937 + std::normal_distribution) the "
                        "scalar engine, for comparison only. 'auto' = ars where the "
                        "CPU has AES-NI, else philox. A seed reproduces a run bit for "
                        "bit with the same engine; pin one (e.g. philox) to "
                        "reproduce runs across CPUs.");
      prm.declare_entry("Threads",
                        "0",
                        Integer(0, 1024),
                        "Worker threads; 0 = all cores (shared among the MPI ranks on "
                        "a machine). Results are bitwise "
                        "identical for any number.");
      prm.declare_entry("Burn-in relaxation times",
                        "10",
                        Double(0),
                        "Time run before measuring, in relaxation times (walkers "
                        "start from the Langevin Gaussian). Every time of this "
                        "subsection counts in the relaxation time M/Gamma of the "
                        "scene's Langevin theory, or in 1/(gamma_b/M + r(u)) where "
                        "the gas's gamma_g/M exceeds its collision rate r(u) (an "
                        "intruder lighter than the grains cannot relax faster than "
                        "its collisions; summary.json time_unit; "
                        "docs/monte_carlo.md, 'The time unit').");
      prm.declare_entry("Measurement relaxation times",
                        "100",
                        Double(0),
                        "Measured time per walker, in relaxation times. "
                        "Statistical errors scale as 1/sqrt(Walkers x this).");
      prm.declare_entry("Sample interval",
                        "0",
                        Double(0),
                        "Time between samples of V, in relaxation times; 0 = 0.25. "
                        "It is also the lag step of C(t).");
      prm.declare_entry("Max lag",
                        "0",
                        Double(0),
                        "Largest lag of C(t) = <V_x(t) V_x(0)>, in relaxation times; "
                        "0 = 8.");
      prm.declare_entry("Correlation cutoff",
                        "5",
                        Double(0),
                        "D_tr = int C dt: trapezoid up to the first lag where C < 3 "
                        "stderr, at most this many relaxation times, plus a fitted "
                        "exponential tail. Must be > 0.");
      prm.declare_entry("Histogram half width",
                        "0",
                        Double(0),
                        "Half width L of the square [-L, L]^2 of the P(V) histogram, "
                        "in reference thermal speeds sqrt(T_ref/M) (the FE domain "
                        "convention, T_ref the Langevin T_tr); 0 = automatic: "
                        "5 thermal speeds + |<V>|.");
      prm.declare_entry(
          "Histogram bins", "64", Integer(1, 4096), "Bins of the histogram per axis.");
      prm.declare_entry("Batches",
                        "20",
                        Integer(20, 100000),
                        "Walkers are split into this many batches; every error bar "
                        "is the scatter of the batch estimates (>= 20, so that "
                        "(estimate - truth)/error is Student-t with >= 19 degrees "
                        "of freedom).");
    }
    prm.leave_subsection();
  }

  double
  monte_carlo_time_unit(const Scene &scene)
  {
    const bool gas = scene.gas_model != "none";
    // Without a source there is no run (its checks say so); M/Gamma then.
    return scene.bath || gas ? monte_carlo::time_unit(scene.physics, scene.bath, gas)
                             : scene.reference_theory().relaxation_time();
  }

  monte_carlo::Settings
  monte_carlo_settings(const Scene &scene)
  {
    AssertThrow(scene.parameters != nullptr,
                ExcMessage("Monte Carlo: the scene has no parameter handler."));
    dealii::ParameterHandler &prm    = *scene.parameters;
    const auto                theory = scene.reference_theory();
    const double              tau    = monte_carlo_time_unit(scene);
    const double v_ref = std::sqrt(theory.T_tr / scene.physics.intruder_mass);

    monte_carlo::Settings s;
    prm.enter_subsection("Monte Carlo");
    s.n_walkers              = prm.get_integer("Walkers");
    s.seed                   = prm.get_integer("Seed");
    const std::string engine = prm.get("Random engine");
    s.random_engine          = engine == "ars"       ? monte_carlo::RandomEngine::ars
                               : engine == "philox"  ? monte_carlo::RandomEngine::philox
                               : engine == "mt19937" ? monte_carlo::RandomEngine::mt19937
                                                     : monte_carlo::RandomEngine::automatic;
    s.n_threads              = prm.get_integer("Threads");
    // All cores, shared among the MPI ranks on this machine (app/parallel.h).
    if (s.n_threads == 0 && n_local_ranks() > 1)
      s.n_threads = std::max(1u, std::thread::hardware_concurrency() / n_local_ranks());
    s.burn_in_relaxation_times     = prm.get_double("Burn-in relaxation times");
    s.measurement_relaxation_times = prm.get_double("Measurement relaxation times");
    const double interval          = prm.get_double("Sample interval");
    const double max_lag           = prm.get_double("Max lag");
    s.correlation_cutoff_relaxation_times = prm.get_double("Correlation cutoff");
    const double half_width               = prm.get_double("Histogram half width");
    s.n_histogram_bins                    = prm.get_integer("Histogram bins");
    s.n_batches                           = prm.get_integer("Batches");
    prm.leave_subsection();

    s.sample_interval      = interval * tau;
    s.max_lag              = max_lag * tau;
    s.histogram_half_width = half_width * v_ref;
    s.progress             = false;

    const auto number = [](const double x)
    {
      std::ostringstream o;
      o << x;
      return o.str();
    };
    AssertThrow(s.random_engine != monte_carlo::RandomEngine::ars ||
                    monte_carlo::cpu_has_aes_ni(),
                ExcMessage("Monte Carlo/Random engine = ars needs a CPU with AES-NI, "
                           "which this one lacks. Use philox (or auto)."));
    AssertThrow(
        s.n_walkers >= s.n_batches,
        ExcMessage("Monte Carlo/Walkers = " + std::to_string(s.n_walkers) +
                   " is below Monte Carlo/Batches = " + std::to_string(s.n_batches) +
                   ": every batch needs at least one walker. Raise Walkers."));
    AssertThrow(
        s.measurement_relaxation_times > 0,
        ExcMessage("Monte Carlo/Measurement relaxation times = 0: nothing would "
                   "be measured. Use a positive time (e.g. 100)."));
    const double step = interval > 0 ? interval : 0.25;
    const double lag  = max_lag > 0 ? max_lag : 8.0;
    AssertThrow(step <= s.measurement_relaxation_times,
                ExcMessage("Monte Carlo/Sample interval = " + number(step) +
                           " relaxation times exceeds Monte Carlo/Measurement "
                           "relaxation times = " +
                           number(s.measurement_relaxation_times) +
                           ": not a single sample. Shorten the interval."));
    AssertThrow(lag <= s.measurement_relaxation_times,
                ExcMessage("Monte Carlo/Max lag = " + number(lag) +
                           " relaxation times exceeds the measurement time (" +
                           number(s.measurement_relaxation_times) +
                           "): C(t) needs pairs of samples that far apart. Measure "
                           "longer or lower Max lag."));
    AssertThrow(
        s.correlation_cutoff_relaxation_times > 0,
        ExcMessage("Monte Carlo/Correlation cutoff = 0: D_tr integrates the "
                   "measured C(t) up to this time; use a positive value (e.g. 5)."));
    // Resource guard (docs/stability.md): before anything is allocated.
    if (scene.memory_budget > 0 && (scene.bath || scene.gas_model != "none"))
    {
      std::string what;
      double      bytes = 0;
      try
      {
        bytes = monte_carlo::memory_estimate(
            scene.physics, scene.bath, scene.gas_model != "none", s, &what);
      }
      catch (const std::invalid_argument &)
      {
        // the engine's own checks report it when the run starts
      }
      AssertThrow(bytes <= scene.memory_budget,
                  ExcMessage("the Monte Carlo would need about " + what +
                             ", more than the memory budget of " +
                             format_bytes(scene.memory_budget) + " (" +
                             scene.memory_budget_origin +
                             "); lower Monte Carlo/Walkers, Measurement relaxation "
                             "times or Histogram bins, or raise Batches, or raise "
                             "Resources/Memory budget if the machine has the memory"));
    }
    return s;
  }

  void
  set_checkpoints(RunRecord             &record,
                  const Scene           &scene,
                  monte_carlo::Settings &settings)
  {
    if (const auto &r = record.resumed_state(); !r.is_null())
    {
      settings.resume_batches = r.at("batches");
      // A distributed run's timer checkpoints: every rank's own batches.
      for (const auto &share : record.resumed_shares())
        if (share.contains("batches"))
          settings.resume_batches.update(share["batches"]);
    }
    settings.checkpoint_interval_s = 60 * scene.output.checkpoint_interval_minutes;
    settings.checkpoint            = [&record](const nlohmann::json &batches) {
      record.checkpoint({{"batches", batches}});
    };
  }

  monte_carlo::Result
  run_scene_monte_carlo(const Scene &scene, const monte_carlo::Settings &settings)
  {
    try
    {
      return monte_carlo::run_monte_carlo(
          scene.physics, scene.bath, scene.gas_model != "none", settings);
    }
    catch (const std::invalid_argument &e)
    {
      // monte_carlo_settings() checks what a scene can get wrong; anything
      // left is reported with the engine's own wording.
      AssertThrow(false, ExcMessage(std::string("Monte Carlo: ") + e.what()));
    }
    return {};
  }

  std::vector<std::string>
  monte_carlo_effect_summaries(const Scene &scene)
  {
    const auto              &p   = scene.physics;
    const auto               gas = scene.gas_state();
    std::vector<std::string> lines;
    std::ostringstream       s;
    s << std::setprecision(6);
    if (scene.bath)
    {
      s << "bath: exact Ornstein-Uhlenbeck transition between events, gamma_b = "
        << p.bath_drag << ", T_b = " << p.bath_temperature;
      lines.push_back(s.str());
      s.str("");
    }
    if (scene.gas_model != "none")
    {
      s << "gas collisions: the exact collision process of the master equation "
           "(thinning, jump factor k = (1+alpha) m/(M+m) = "
        << kernels::jump_factor(p) << ", chi = " << gas.chi << ", T_g = " << gas.T_g
        << ", u = (" << p.gas_mean_velocity[0];
      for (unsigned int i = 1; i < p.dimension; ++i)
        s << ", " << p.gas_mean_velocity[i];
      s << ")); Effects/Gas model = " << scene.gas_model
        << " only switches the gas on, no FE truncation is involved";
      lines.push_back(s.str());
      s.str("");
      s << "Enskog correction: " << (p.enskog_correction ? "on" : "off")
        << ", g2 = " << gas.g2;
      lines.push_back(s.str());
    }
    return lines;
  }

  nlohmann::json
  monte_carlo_summary(const Scene &scene, const monte_carlo::Result &result)
  {
    nlohmann::json summary = monte_carlo::summary_json(result);
    summary["scene"]       = scene.file;
    summary["task"]        = scene.task;
    std::vector<std::string> effects;
    if (scene.bath)
      effects.push_back("bath");
    if (scene.gas_model != "none")
      effects.push_back("master-equation-collisions");
    summary["effects"]          = effects;
    summary["effect_summaries"] = monte_carlo_effect_summaries(scene);
    // The paper's Fig. 2 quantity: the gas's share of the drag, from the
    // measured initial decay rate of C(t), gamma_g = M (-C'(0)/C(0)) - gamma_b
    // (the Langevin value is theory.gamma_g).
    const double M                = scene.physics.intruder_mass;
    const double gamma_b          = scene.bath ? scene.physics.bath_drag : 0.0;
    summary["gamma_g"]            = M * result.initial_decay_rate.value - gamma_b;
    summary["gamma_g_stderr"]     = M * result.initial_decay_rate.error;
    summary["gas_model_in_scene"] = scene.gas_model;
    summary["physics"]            = physics_summary(scene);
    summary["theory"]             = theory_summary(scene);
    summary["notes"]              = std::vector<std::string>{
                     "the Monte Carlo samples the exact master equation (exact collision process, "
                                  "exact bath transition); Effects/Gas model only switches the gas on"};
    summary["warnings"] = scene.warnings;
    return summary;
  }

  void
  validate_monte_carlo_scene(const Scene &scene)
  {
    monte_carlo_settings(scene);
    AssertThrow(scene.gas_model == "none" ||
                    find_effect(scene.gas_model).role != EffectRole::test,
                ExcMessage("Effects/Gas model = " + scene.gas_model +
                           " is a solver test, not a collision process the Monte Carlo "
                           "could sample; use a physics model (e.g. langevin) with "
                           "Task = " +
                           scene.task + "."));
  }
  namespace
  {
    /// Every numeric leaf of \p node as a path ("a/b", array elements "a/*").
    void
    numeric_leaves(const nlohmann::json     &node,
                   const std::string        &prefix,
                   std::vector<std::string> &out)
    {
      if (node.is_object())
        for (auto it = node.begin(); it != node.end(); ++it)
          numeric_leaves(*it, prefix + it.key() + "/", out);
      else if (node.is_array())
      {
        if (!node.empty() && node[0].is_number())
          out.push_back(prefix + "*");
      }
      else if (node.is_number())
        out.push_back(prefix.substr(0, prefix.size() - 1));
    }
  } // namespace

  std::vector<std::string>
  monte_carlo_quantities()
  {
    std::vector<std::string> mc;
    numeric_leaves(monte_carlo::summary_json(monte_carlo::Result{}), "", mc);
    mc.insert(mc.end(), {"gamma_g", "gamma_g_stderr", "wall_time_s", "mpi_ranks"});
    return mc;
  }
} // namespace granbath
