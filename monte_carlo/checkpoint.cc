// A batch's sums as JSON, for checkpoints of interrupted runs: nlohmann::json
// writes doubles with the shortest representation that reads back to the same
// double, so a resumed run's batches are bitwise those of the interrupted one.

#include "batch_sums.h"

namespace granbath::monte_carlo::internal
{
  nlohmann::json
  batch_to_json(const BatchSums &b)
  {
    return {{"n_walkers", b.n_walkers},
            {"n_samples", b.n_samples},
            {"time", b.time},
            {"s1", b.s1},
            {"s2", b.s2},
            {"s3", b.s3},
            {"s4", b.s4},
            {"v_dot_D1", b.v_dot_D1},
            {"trace_D2", b.trace_D2},
            {"rate", b.rate},
            {"measured_collisions", b.measured_collisions},
            {"jump_squared", b.jump_squared},
            {"collisions", b.collisions},
            {"candidates", b.candidates},
            {"cap_events", b.cap_events},
            {"violations", b.violations},
            {"histogram", b.histogram},
            {"outside", b.outside},
            {"correlation", b.correlation}};
  }

  BatchSums
  batch_from_json(const nlohmann::json &j)
  {
    BatchSums b;
    b.n_walkers = j.at("n_walkers");
    b.n_samples = j.at("n_samples");
    b.time      = j.at("time");
    // A 2D checkpoint may carry only the x and y entries (the others are 0).
    for (std::size_t i = 0; i < 3 && i < j.at("s1").size(); ++i)
      b.s1[i] = j.at("s1").at(i);
    for (std::size_t i = 0; i < 3 && i < j.at("s3").size(); ++i)
      b.s3[i] = j.at("s3").at(i);
    for (std::size_t i = 0; i < 6 && i < j.at("s2").size(); ++i)
      b.s2[i] = j.at("s2").at(i);
    b.s4                  = j.at("s4");
    b.v_dot_D1            = j.at("v_dot_D1");
    b.trace_D2            = j.at("trace_D2");
    b.rate                = j.at("rate");
    b.measured_collisions = j.at("measured_collisions");
    b.jump_squared        = j.at("jump_squared");
    b.collisions          = j.at("collisions");
    b.candidates          = j.at("candidates");
    b.cap_events          = j.at("cap_events");
    b.violations          = j.at("violations");
    b.histogram           = j.at("histogram").get<std::vector<double>>();
    b.outside             = j.at("outside");
    b.correlation         = j.at("correlation").get<std::vector<double>>();
    return b;
  }
} // namespace granbath::monte_carlo::internal
