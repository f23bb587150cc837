#pragma once
// Solve a scene to an accuracy: the FE layer's one entry point for a task
// (docs/architecture.md, "Data flow"). It picks the way (the stationary state
// directly, an evolution on one mesh, or one on stage meshes that follow the
// distribution), estimates the discretisation error (solver/accuracy.h) and,
// for a target accuracy, climbs the resolution ladder until the estimate
// meets it. It returns one SceneSolution; the task formats and writes it.
// What the task must see as the solve goes (each output time for its files
// and checkpoints, the progress lines) it sees through a SolveObserver.

#include <kernels/choice.h>
#include <solver/accuracy.h>
#include <solver/adaptive_evolution.h>
#include <solver/fokker_planck.h>
#include <solver/time_integrator.h>

#include <deal.II/lac/vector.h>

#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace granbath
{
  /// A quantity whose estimated error a target accuracy bounds.
  enum class TargetQuantity
  {
    T_tr,
    a2,
    mean_velocity,
    P_L1
  };

  /// The summary's name of \p q (T_tr, a2, mean_velocity, P_L1).
  std::string
  target_quantity_key(TargetQuantity q);

  /// The error of \p q in \p e.
  double
  error_of(const QuantityErrors &e, TargetQuantity q);

  /// Subsection Accuracy (docs/accuracy.md): the error estimate and the
  /// target accuracy. Declares and parses its own subsection.
  struct AccuracySettings
  {
    enum class Estimate
    {
      automatic,
      on,
      off
    };
    static constexpr ChoiceTable<Estimate, 3> estimate_words{
        {{Estimate::automatic, "auto"}, {Estimate::on, "on"}, {Estimate::off, "off"}}};
    Estimate                    estimate = Estimate::automatic;
    double                      target   = 0; ///< relative error; 0 = off
    std::vector<TargetQuantity> quantities{TargetQuantity::T_tr};
    double                      dof_budget = 1e6;
    unsigned int                max_levels = 6;

    static void
    declare_parameters(dealii::ParameterHandler &prm);
    /// From the handler's subsection Accuracy (the defaults for null).
    static AccuracySettings
    parse_parameters(dealii::ParameterHandler *prm);

    bool
    targeted() const
    {
      return target > 0;
    }
  };

  enum class SolveKind
  {
    stationary,
    evolve
  };

  /// The running extremes a staged evolution reports over all output times.
  struct StagedExtremes
  {
    double max_exact = 0, min_ratio = 1, initial_ratio = 1;
  };

  /// An evolution at an output time: what a checkpoint holds and a resume
  /// continues from (docs/stability.md, "Interruption and resume").
  struct EvolutionState
  {
    double                    t              = 0; ///< scaled
    unsigned int              n_observed     = 0; ///< output times done, t0 included
    double                    initial_mass   = 0;
    double                    max_mass_drift = 0;
    TimeIntegrationStatistics stats;
    dealii::Vector<double>    y;
    /// On stage meshes: where the run stands, and the extremes so far.
    bool           staged = false;
    StagedState    where;
    StagedExtremes extremes;
  };

  /// One rung of the target accuracy's ladder.
  struct AccuracyLevel
  {
    Resolution     resolution;
    unsigned int   n_dofs;
    QuantityErrors relative;
    double         wall_s;
  };

  /// The resolution \p s solves at, and \p s at resolution \p r.
  Resolution
  resolution_of(const FeSettings &s);
  void
  apply(const Resolution &r, FeSettings &s);

  /// What a scene's solve computed.
  template <int dim> struct SceneSolution
  {
    /// The settings the answer was solved with (a target accuracy's last
    /// level: its resolution).
    FeSettings settings;
    /// The problem of the answer (on stage meshes: the last stage's).
    std::shared_ptr<const FokkerPlanckProblem<dim>> problem;
    Diagnostics                                     last{};
    dealii::Vector<double>                          final_state;
    /// Evolve: the state at the last output time (the whole run's
    /// statistics once complete).
    EvolutionState evolution;
    double         solve_seconds = 0; ///< the stationary solve's
    /// Evolve on one mesh: what the projection of the initial condition did
    /// (solver/positive_projection.h) and T_tr of the projection at t = 0.
    std::optional<PositiveProjectionReport> initial_projection;
    double                                  initial_T_tr = 0;
    /// On stage meshes: the stages.
    bool                        staged = false;
    std::vector<EvolutionStage> stages;
    /// The error estimate, or null: none asked, or its second solve failed
    /// (estimate_failure then holds why; the answer stands).
    std::unique_ptr<ErrorEstimate> estimate;
    std::exception_ptr             estimate_failure;
    std::vector<AccuracyLevel>     levels; ///< a target accuracy's rungs
    /// Stopped by an interruption: the answer is the state at the last
    /// output time (during the error estimate: the complete evolution).
    bool interrupted = false;
  };

  /// What a task sees of the solve while it runs. The defaults do nothing.
  template <int dim> class SolveObserver
  {
  public:
    virtual ~SolveObserver() = default;
    /// A level of the ladder starts (0 first).
    virtual void
    level_started(unsigned int /*level*/)
    {
    }
    /// The first level's problem is built on one mesh, or (\p problem null)
    /// the first level's staged evolution starts.
    virtual void
    problem_ready(const FokkerPlanckProblem<dim> * /*problem*/)
    {
    }
    /// The first level's initial condition was limited to P >= 0 in its
    /// projection (its T_tr there \p T_tr_projection).
    virtual void
    initial_projection_limited(const PositiveProjectionReport & /*report*/,
                               double /*T_tr_projection*/)
    {
    }
    /// Run \p solve, the stationary solve on \p n_dofs dofs (e.g. under a
    /// progress line).
    virtual dealii::Vector<double>
    stationary_solve(unsigned int /*n_dofs*/,
                     const std::function<dealii::Vector<double>()> &solve)
    {
      return solve();
    }
    /// The stationary state \p h of \p problem (diagnostics \p d).
    virtual void
    stationary_state(const FokkerPlanckProblem<dim> & /*problem*/,
                     const dealii::Vector<double> & /*h*/,
                     const Diagnostics & /*d*/)
    {
    }
    /// An evolution reached an output time (t = 0 included unless
    /// resumed): \p state there on \p problem's mesh, diagnostics \p d.
    virtual void
    output_time(const FokkerPlanckProblem<dim> & /*problem*/,
                const EvolutionState & /*state*/,
                const Diagnostics & /*d*/)
    {
    }
    /// A staged evolution is complete.
    virtual void
    stages_done(const std::vector<EvolutionStage> & /*stages*/,
                double /*max_transfer_error*/)
    {
    }
    /// The level just solved misses the target: the next is \p next.
    virtual void
    next_level(const AccuracyLevel & /*solved*/,
               TargetQuantity /*worst*/,
               double /*worst_error*/,
               const Resolution & /*next*/)
    {
    }
  };

  /// The output times, in relaxation times: every Output interval, and the end.
  std::vector<double>
  output_times(const TimeSteppingSettings &time);

  /// Whether an evolve of \p settings runs on stage meshes (Mesh/Adapt in
  /// time: true, or auto and far_from_stationary()).
  template <int dim>
  bool
  evolves_in_stages(const FeSettings &settings);

  /// Solve \p settings (its active effects on its mesh) as \p kind asks, to
  /// the accuracy \p accuracy asks. \p resume: the evolution state of an
  /// interrupted run's first level (its checkpoint). Throws a one-line
  /// dealii::ExcMessage when a target accuracy cannot be reached (a floor,
  /// the level or dof budget, ARKODE's smallest tolerance).
  /// Instantiated for d = 2.
  template <int dim>
  SceneSolution<dim>
  solve_scene(const FeSettings       &settings,
              SolveKind               kind,
              const AccuracySettings &accuracy,
              const EvolutionState   *resume,
              SolveObserver<dim>     &observer);
} // namespace granbath
