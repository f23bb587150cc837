#pragma once
// Task = compare (the task itself: compare.cc, registered in
// app/task_registry.cc): for one scene's physics, the FE stationary state of
// every registered physics gas model (langevin, kramers-moyal, ...) against the
// master-equation Monte Carlo, quantity by quantity, with error bars and a
// verdict (docs/comparison.md).
//
// Quantities: T_tr, a2, the initial decay rate -C'(0)/C(0) of the velocity
// autocorrelation, D_tr = int C dt, and the L1 distance of the FE P(V) to the
// Monte Carlo histogram (the FE P integrated over each bin).
//
// Error bars. Monte Carlo: its batch standard errors. FE: the change under one
// uniform refinement (Mesh/Cells per thermal speed doubled, same domain); the
// finer solution is the one reported, so for a converging discretisation the
// bar is an over-estimate. The verdict for T_tr, a2, the decay rate and D_tr is
// |FE - MC| <= 3 sqrt(err_FE^2 + err_MC^2).
//
// L1 noise floor. Even an exact FE P has a positive L1 distance to a noisy
// histogram: with independent Gaussian bin errors s_b (the batch errors, made
// unbiased by c4(n_batches)), E L1 = sqrt(2/pi) sum_b s_b and
// Var L1 = (1 - 2/pi) sum_b s_b^2 (plus the uncertainty of the floor estimate
// itself). The verdict is "agrees" when L1 - floor <= 3 sqrt(Var + err_FE^2):
// the FE P is then indistinguishable from the Monte Carlo at this sample size.

#include <app/scene.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace granbath
{
  /// One row entry: a value with its error bar (one standard deviation for the
  /// Monte Carlo, the refinement change for the FE).
  struct ComparedValue
  {
    double value = 0, error = 0;
  };

  /// Verdict of one FE model on one quantity.
  struct Verdict
  {
    double z      = 0;     ///< (FE - MC)/combined error; for L1: (L1 - floor)/sd
    bool   agrees = false; ///< |z| <= 3 (L1: z <= 3)
  };

  /// The comparison of one scene, as written to compare.json.
  struct Comparison
  {
    std::vector<std::string>   quantities;      ///< T_tr, a2, decay_rate, D_tr, L1
    std::vector<std::string>   models;          ///< FE gas models, registry order
    std::vector<ComparedValue> monte_carlo;     ///< per quantity (L1: the noise floor)
    double                     L1_noise_sd = 0; ///< sd of L1 under agreement
    std::vector<std::vector<ComparedValue>> fe; ///< [model][quantity]
    std::vector<std::vector<Verdict>>       verdicts; ///< [model][quantity]
    std::vector<double> langevin_theory;              ///< per quantity (NaN for L1)
  };

  /// The comparison as a markdown table (the content of compare.md).
  std::string
  comparison_markdown(const Scene &scene, const Comparison &comparison);

  /// compare.json's content.
  nlohmann::json
  comparison_json(const Comparison &comparison);

} // namespace granbath
// Files written (each atomically, summary.json last): compare.json,
// compare.md, summary.json (the comparison, the theory and physics blocks, and
// the Monte Carlo summary), the Monte Carlo's autocorrelation.csv and
// histogram.csv, per FE model fe_autocorrelation_<model>.csv (t, C) and
// fe_profile_<model>.csv (P along the +V_x axis through the mean), and
// parameters.prm.
