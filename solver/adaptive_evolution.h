#pragma once
// A mesh that follows the distribution: stage-wise remeshing of the evolution
// (docs/stability.md, "A mesh that follows the distribution").
//
// One static mesh must cover and resolve both ends of an evolution; a start
// far from the stationary state (cold, hot, offset by many thermal speeds)
// then needs cells of the narrowest width over the box of the widest, and the
// dofs grow with the square of the ratio. Here the evolution is split into
// stages. Each stage's automatic mesh (meshes/velocity_mesh.h: box, uniform core,
// graded cells) is designed from the measured mean and temperature of the
// distribution at the stage start and from where it is predicted to be at the
// stage end (meshes/stage_planner.h: the Ornstein-Uhlenbeck relaxation of the
// mean and the variance, or the Gaussian closure's variance where the effects
// declare it; the path between the two ends lies inside their covering box,
// both being monotone in t). The stage ends when the predicted width would change
// by more than the factor max_width_ratio or the mean move by more than max_mean_shift
// of the narrower width, so stages grow as the distribution slows down, and the last
// one runs to the end. At a stage boundary P is L2 projected onto the new mesh, its
// discrete mass c^T h restored exactly by a rescale (the relative L2 change of P and
// the mass outside the new mesh are reported), and ARKODE restarts from it.

#include <meshes/stage_planner.h>
#include <solver/accuracy.h>
#include <solver/fokker_planck.h>
#include <solver/settings.h>
#include <solver/time_integrator.h>

#include <deal.II/lac/vector.h>

#include <functional>
#include <memory>
#include <vector>

namespace granbath
{
  struct AdaptiveEvolutionSettings
  {
    /// How far a stage may carry P (meshes/stage_planner.h).
    meshes::StageLimits limits;
    /// A narrowing stage on the Gaussian-ratio unknown is solved this many
    /// Element degrees higher than the scene's: h = P/w then ends with 1.29
    /// times P's width, and its tail on cells of one thermal speed needs
    /// it (docs/stability.md, "Narrowing stages").
    unsigned int narrowing_degree_increase = 1;
  };

  /// One stage of an adaptive evolution (times in relaxation times).
  struct EvolutionStage
  {
    double       t_start = 0;
    double       t_end   = 0;
    unsigned int n_dofs  = 0;
    unsigned int n_cells = 0;
    unsigned int degree  = 0; ///< the stage's element degree
    /// ||P_new - P_old||_2 / ||P_old||_2 of the transfer onto this stage's
    /// mesh, before the mass rescale (0 for the first stage).
    double transfer_error = 0;
    /// Share of the discrete mass the projection lost (or gained) and the
    /// rescale restored: 1 - c_new^T h_new / c_old^T h_old.
    double transfer_mass_defect = 0;
    /// Measured (scaled) mean (d components) and thermal speed at the stage
    /// start.
    std::vector<double> start;
    double              assembly_time_s = 0;
    long                n_steps         = 0;
    /// The stage's design (scaled mean_1, ..., mean_d, variance): measured at
    /// its start, predicted at its end. With t_start and t_end they rebuild
    /// the stage's mesh exactly (a checkpoint, the error estimate's replay).
    std::vector<double> from, to;
    /// The weight of its ratio unknown, as chosen on the stage's first build
    /// (FokkerPlanckProblem::weight_choice()): a rebuild takes it back.
    WeightChoice weight = WeightChoice::none;
  };

  /// Where a staged evolution stands at an output time: with the state there
  /// (on the current stage's mesh), what a checkpoint needs to rebuild the
  /// stage and continue it with the uninterrupted run's steps
  /// (docs/stability.md, "Interruption and resume").
  struct StagedState
  {
    double t = 0; ///< the output time (scaled)
    /// The stages done and, last, the current one (its n_steps not final).
    std::vector<EvolutionStage> stages;
    TimeIntegrationStatistics   completed; ///< summed over the stages done
    /// The current stage's own counts, next step and factorisation gamma.
    TimeIntegrationStatistics stage;
  };

  /// How evolve_adaptively starts: afresh (the defaults), from a checkpoint
  /// (\p resume and the state \p resume_y at resume->t), or replaying the
  /// stages of an earlier run (\p replay: the same stage meshes, for the
  /// error estimate's second runs at another degree or tolerance).
  struct StagedStart
  {
    const StagedState                 *resume   = nullptr;
    const dealii::Vector<double>      *resume_y = nullptr;
    const std::vector<EvolutionStage> *replay   = nullptr;
  };

  template <int dim> struct AdaptiveEvolution
  {
    std::vector<EvolutionStage>                     stages;
    TimeIntegrationStatistics                       stats;   ///< summed over the stages
    std::shared_ptr<const FokkerPlanckProblem<dim>> problem; ///< the last stage's
    dealii::Vector<double>                          state; ///< on the last stage's mesh
    /// Stopped by interrupt_requested() (kernels/interrupt.h): problem and
    /// state are then those of the last output time observed, not the end.
    bool interrupted = false;
  };

  /// Called at t = 0 (not on a resume) and at each output time with the
  /// stage's problem, the scaled time, the state on that problem's mesh, the
  /// statistics of the whole run so far and where the run stands.
  template <int dim>
  using StageObserver = std::function<void(const FokkerPlanckProblem<dim> &,
                                           double,
                                           const dealii::Vector<double> &,
                                           const TimeIntegrationStatistics &,
                                           const StagedState &)>;

  /// 'Mesh/Adapt in time = auto': on when the start is far from the
  /// stationary state, i.e. when a Gaussian start with the automatic domain
  /// would make the static mesh's core more than \p max_static_ratio times
  /// wider, per axis, than the stationary state's own core at the same cell
  /// width (the dofs grow with its square), and the operator has no jump
  /// kernel (reassembling one per stage costs more than the static mesh).
  template <int dim>
  bool
  far_from_stationary(const FeSettings &settings, double max_static_ratio = 3.0);

  /// Evolve the scene's initial condition (a Gaussian; automatic domain)
  /// through \p output_times (relaxation times, increasing, > 0) in stages.
  /// Each stage's mesh passes the memory guard (solver/resources.h) before it is
  /// built. An interruption stops at the last output time (the integrator
  /// discards the segment it came in). Instantiated for d = 2.
  template <int dim>
  AdaptiveEvolution<dim>
  evolve_adaptively(const FeSettings                &settings,
                    const AdaptiveEvolutionSettings &adaptive,
                    const std::vector<double>       &output_times,
                    const StageObserver<dim>        &observer,
                    const StagedStart               &start = {});

  /// The error estimate of a staged run \p fine (complete; diagnostics \p d
  /// at the last output time), as solver/accuracy.h's for one mesh but with the
  /// second runs replaying \p fine's stages: space, the same stage meshes
  /// one Element degree higher; time, the same stage meshes with both
  /// tolerances 100 times tighter. Stops early (result partial) when
  /// interrupt_requested().
  template <int dim>
  ErrorEstimate
  estimate_staged_errors(const FeSettings             &settings,
                         const AdaptiveEvolution<dim> &fine,
                         const Diagnostics            &d,
                         const std::vector<double>    &output_times);
} // namespace granbath
