// Result files of the Monte Carlo. Each file is written to NAME.tmp and renamed
// into place, so a reader never sees a half-written file.

#include "monte_carlo.h"

#include <fstream>
#include <functional>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace granbath::monte_carlo
{
  namespace
  {
    void
    write_atomically(const std::filesystem::path               &file,
                     const std::function<void(std::ostream &)> &write)
    {
      std::filesystem::path tmp = file;
      tmp += ".tmp";
      {
        std::ofstream out(tmp);
        if (!out)
          throw std::runtime_error("monte carlo: cannot open " + tmp.string() +
                                   " for writing");
        out << std::setprecision(17);
        write(out);
        out.flush();
        if (!out)
          throw std::runtime_error("monte carlo: writing " + tmp.string() + " failed");
      }
      std::filesystem::rename(tmp, file);
    }

    void
    put(nlohmann::json &j, const std::string &name, const Estimate &e)
    {
      j[name]             = e.value;
      j[name + "_stderr"] = e.error;
    }
  } // namespace

  nlohmann::json
  summary_json(const Result &r)
  {
    nlohmann::json j;
    put(j, "T_tr", r.T_tr);
    put(j, "a2", r.a2);
    put(j, "D_tr", r.D_tr);
    j["D_tr_cutoff_time"]     = r.D_tr_cutoff_time;
    j["D_tr_tail"]            = r.D_tr_tail;
    j["D_tr_tail_rate"]       = r.D_tr_tail_rate;
    j["dimension"]            = r.dimension;
    j["mean_velocity"]        = nlohmann::json::array();
    j["mean_velocity_stderr"] = nlohmann::json::array();
    for (unsigned int i = 0; i < r.dimension; ++i)
    {
      j["mean_velocity"].push_back(r.mean_velocity[i].value);
      j["mean_velocity_stderr"].push_back(r.mean_velocity[i].error);
    }
    j["collisions"]            = r.collisions;
    j["candidates"]            = r.candidates;
    j["cap_events"]            = r.cap_events;
    j["collisions_per_second"] = r.collisions_per_second;
    j["bound_violations"]      = r.bound_violations;
    put(j, "collision_rate", r.collision_rate);
    put(j, "kernel_collision_rate", r.kernel_collision_rate);
    put(j, "collision_rate_balance", r.collision_rate_balance);
    put(j, "jump_squared_per_collision", r.jump_squared);
    put(j, "jump_variance_balance", r.jump_variance_balance);
    put(j, "initial_decay_rate", r.initial_decay_rate);
    put(j, "energy_balance", r.energy_balance);
    j["walkers"]                       = r.n_walkers;
    j["seed"]                          = r.seed;
    j["threads"]                       = r.n_threads;
    j["batches"]                       = r.n_batches;
    j["batches_done"]                  = r.n_batches_done;
    j["random_engine"]                 = r.random_engine;
    j["bath"]                          = r.bath;
    j["gas"]                           = r.gas;
    j["centred"]                       = r.centred;
    j["relaxation_time"]               = r.relaxation_time;
    j["time_unit"]                     = r.time_unit;
    j["burn_in_time"]                  = r.burn_in_time;
    j["burn_in_collisions_per_walker"] = r.collision_rate.value * r.burn_in_time;
    j["measurement_time"]              = r.measurement_time;
    j["sample_interval"]               = r.sample_interval;
    j["samples_per_walker"]            = r.n_samples;
    j["candidate_horizon"]             = r.candidate_horizon;
    j["bound_margin"]                  = r.bound_margin;
    j["histogram_half_width"]          = r.histogram_half_width;
    j["histogram_bins"]                = r.n_histogram_bins;
    j["histogram_outside_fraction"]    = r.histogram_outside_fraction;
    j["wall_seconds"]                  = r.wall_seconds;
    return j;
  }

  void
  write_summary_json(const Result &r, const std::filesystem::path &file)
  {
    const nlohmann::json j = summary_json(r);
    write_atomically(file, [&](std::ostream &out) { out << j.dump(2) << '\n'; });
  }

  std::string
  autocorrelation_csv(const Result &r)
  {
    std::ostringstream out;
    out << std::setprecision(17) << "t,C,stderr\n";
    for (std::size_t l = 0; l < r.C.size(); ++l)
      out << r.lag_time[l] << ',' << r.C[l] << ',' << r.C_error[l] << '\n';
    return out.str();
  }

  std::string
  histogram_csv(const Result &r)
  {
    std::ostringstream out;
    out << std::setprecision(17) << "vx,vy,density,stderr\n";
    const unsigned int n     = r.n_histogram_bins;
    const double       width = 2.0 * r.histogram_half_width / n;
    // No batch complete (interrupted at once): no estimate.
    if (r.histogram.size() != static_cast<std::size_t>(n) * n)
      return out.str();
    for (unsigned int i = 0; i < n; ++i)
      for (unsigned int k = 0; k < n; ++k)
      {
        const std::size_t c = static_cast<std::size_t>(i) * n + k;
        out << -r.histogram_half_width + (i + 0.5) * width << ','
            << -r.histogram_half_width + (k + 0.5) * width << ',' << r.histogram[c]
            << ',' << r.histogram_error[c] << '\n';
      }
    return out.str();
  }

  void
  write_autocorrelation_csv(const Result &r, const std::filesystem::path &file)
  {
    write_atomically(file, [&](std::ostream &out) { out << autocorrelation_csv(r); });
  }

  void
  write_histogram_csv(const Result &r, const std::filesystem::path &file)
  {
    write_atomically(file, [&](std::ostream &out) { out << histogram_csv(r); });
  }

  void
  write_results(const Result &r, const std::filesystem::path &directory)
  {
    std::filesystem::create_directories(directory);
    write_summary_json(r, directory / "summary.json");
    write_autocorrelation_csv(r, directory / "autocorrelation.csv");
    write_histogram_csv(r, directory / "histogram.csv");
  }
} // namespace granbath::monte_carlo
