#pragma once
// A mesh that follows the distribution: stage-wise remeshing of the evolution
// (docs/stability.md, "A mesh that follows the distribution").
//
// One static mesh must cover and resolve both ends of an evolution; a start
// far from the stationary state (cold, hot, offset by many thermal speeds)
// then needs cells of the narrowest width over the box of the widest, and the
// dofs grow with the square of the ratio. Here the evolution is split into
// stages. Each stage's automatic mesh (fe/velocity_mesh.h: box, uniform core,
// graded cells) is designed from the measured mean and temperature of the
// distribution at the stage start and from where it is predicted to be at the
// stage end, by the Ornstein-Uhlenbeck relaxation in scaled units
//   mean(t) = mu + (mean_0 - mu) e^{-t},  var(t) = 1 + (var_0 - 1) e^{-2t}
// (the path between the two lies inside their covering box, both ends being
// monotone in t). The stage ends when the predicted width would change by more
// than the factor max_width_ratio or the mean move by more than
// max_mean_shift of the narrower width, so stages grow as the distribution
// slows down, and the last one runs to the end. At a stage boundary P is L2
// projected onto the new mesh, its discrete mass c^T h restored exactly by a
// rescale (the relative L2 change of P and the mass outside the new mesh are
// reported), and ARKODE restarts from it.

#include <fe/fokker_planck.h>
#include <fe/settings.h>
#include <fe/time_integrator.h>

#include <deal.II/lac/vector.h>

#include <functional>
#include <memory>
#include <vector>

namespace granbath
{
  struct AdaptiveEvolutionSettings
  {
    /// Largest predicted change of the width over a stage (factor either way).
    double max_width_ratio = 2.0;
    /// Largest predicted shift of the mean over a stage, in thermal speeds of
    /// the narrower of the two ends.
    double max_mean_shift = 4.0;
  };

  /// One stage of an adaptive evolution (times in relaxation times).
  struct EvolutionStage
  {
    double       t_start = 0;
    double       t_end   = 0;
    unsigned int n_dofs  = 0;
    unsigned int n_cells = 0;
    /// ||P_new - P_old||_2 / ||P_old||_2 of the transfer onto this stage's
    /// mesh, before the mass rescale (0 for the first stage).
    double transfer_error = 0;
    /// Share of the discrete mass the projection lost (or gained) and the
    /// rescale restored: 1 - c_new^T h_new / c_old^T h_old.
    double transfer_mass_defect = 0;
    /// Measured (scaled) mean and thermal speed at the stage start.
    std::array<double, 3> start{{0, 0, 0}};
    double                assembly_time_s = 0;
    long                  n_steps         = 0;
  };

  struct AdaptiveEvolution
  {
    std::vector<EvolutionStage>          stages;
    TimeIntegrationStatistics            stats;   ///< summed over the stages
    std::unique_ptr<FokkerPlanckProblem> problem; ///< the last stage's
    dealii::Vector<double>               state;   ///< on the last stage's mesh
  };

  /// Called at t = 0 and at each output time with the stage's problem, the
  /// scaled time and the state on that problem's mesh.
  using StageObserver = std::function<void(const FokkerPlanckProblem &,
                                           double,
                                           const dealii::Vector<double> &,
                                           const TimeIntegrationStatistics &)>;

  /// 'Mesh/Adapt in time = auto': on when the start is far from the
  /// stationary state, i.e. when a Gaussian start with the automatic domain
  /// would make the static mesh's core more than \p max_static_ratio times
  /// wider, per axis, than the stationary state's own core at the same cell
  /// width (the dofs grow with its square), and the operator has no jump
  /// kernel (reassembling one per stage costs more than the static mesh).
  bool
  far_from_stationary(const FeSettings &settings, double max_static_ratio = 3.0);

  /// Evolve the scene's initial condition (a Gaussian; automatic domain)
  /// through \p output_times (relaxation times, increasing, > 0) in stages.
  AdaptiveEvolution
  evolve_adaptively(const FeSettings                &settings,
                    const AdaptiveEvolutionSettings &adaptive,
                    const std::vector<double>       &output_times,
                    const StageObserver             &observer);
} // namespace granbath
