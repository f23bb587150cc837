#pragma once
// What the FE layer needs to know of a scene: the physics, the effects that
// act, the initial condition, the mesh, the discretisation and the time
// stepping. The application layer (app/scene.h) fills it from a .prm file and
// adds what only it needs (task, output); the FE layer never sees those.

#include <kernels/choice.h>
#include <kernels/gas.h>
#include <kernels/langevin.h>
#include <meshes/mesh_settings.h>
#include <solver/resources.h>
#include <solver/unknown.h>

#include <array>
#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace granbath
{
  /// The components of the list entry \p name of \p prm's current
  /// subsection ("0.1, 0"; its pattern has checked the count and the numbers).
  std::vector<double>
  get_vector(const dealii::ParameterHandler &prm, const std::string &name);

  /// Subsection Initial condition; declares and parses itself.
  struct InitialConditionSettings
  {
    enum class Type
    {
      gaussian, ///< isotropic, of the given temperature and mean
      function  ///< the muparser expression, normalised on the mesh
    };
    static constexpr ChoiceTable<Type, 2> type_words{
        {{Type::gaussian, "gaussian"}, {Type::function, "function"}}};
    Type   type        = Type::gaussian;
    double temperature = 2.0; ///< physical units
    /// Physical units; the first d are the scene's (the third is 0 in 2D).
    std::array<double, 3> mean{{0.0, 0.0, 0.0}};
    unsigned int          mean_components = 2; ///< as the scene wrote it
    std::string           expression;          ///< of vx, vy(, vz) (physical)
    std::string           constants;

    static void
    declare_parameters(dealii::ParameterHandler &prm);
    void
    parse_parameters(dealii::ParameterHandler &prm);
  };

  /// Subsection Time stepping; declares and parses itself.
  struct TimeSteppingSettings
  {
    /// ARKODE's method: DIRK ("implicit", with the mass matrix and
    /// preconditioned GMRES stage solves) or ERK ("explicit").
    enum class Method
    {
      implicit,
      explicit_runge_kutta
    };
    static constexpr ChoiceTable<Method, 2> method_words{
        {{Method::implicit, "implicit"}, {Method::explicit_runge_kutta, "explicit"}}};
    /// The stage solves' preconditioner; automatic is resolved from the
    /// effects' properties (FokkerPlanckProblem::time_settings()).
    enum class Preconditioner
    {
      automatic,
      ilu,
      direct,
      near_field
    };
    static constexpr ChoiceTable<Preconditioner, 4> preconditioner_words{
        {{Preconditioner::automatic, "auto"},
         {Preconditioner::ilu, "ilu"},
         {Preconditioner::direct, "direct"},
         {Preconditioner::near_field, "near-field"}}};
    /// The step-size controller (solver/time_integrator.cc, AlignedSteps):
    /// the elementary controller with full gain, or ARKODE's default PID
    /// reproduced (with align_steps false: ARKODE's own run).
    enum class StepController
    {
      i,
      pid
    };
    static constexpr ChoiceTable<StepController, 2> step_controller_words{
        {{StepController::i, "i"}, {StepController::pid, "pid"}}};

    double         end_time;        ///< in relaxation times M/Gamma
    double         output_interval; ///< in relaxation times
    Method         method = Method::implicit;
    unsigned int   order;
    double         relative_tolerance;
    double         absolute_tolerance;
    Preconditioner preconditioner = Preconditioner::automatic;
    /// Cut the steps before each output time into equal ones (no short
    /// last step with a factorisation of its own; solver/time_integrator.cc,
    /// AlignedSteps). Off: ARKODE's stop time alone.
    bool           align_steps     = true;
    StepController step_controller = StepController::i;
    /// Largest step (scaled time: relaxation times); 0 = none. Steps of
    /// hundreds of relaxation times at a stationary state failed ARKODE's
    /// error test for every smaller step (docs/stability.md, "Long runs").
    double max_step = 20;

    static void
    declare_parameters(dealii::ParameterHandler &prm);
    void
    parse_parameters(dealii::ParameterHandler &prm);
  };

  /// Subsection Discretization; declares and parses itself.
  struct DiscretizationSettings
  {
    /// The unknown asked for: one of solver/unknown.h's, in its words, or
    /// automatic, resolved from the effects' properties
    /// (FokkerPlanckProblem).
    enum class UnknownChoice
    {
      automatic,
      density,
      gaussian_ratio,
      profile_ratio
    };
    static constexpr ChoiceTable<UnknownChoice, 4> unknown_words{
        {{UnknownChoice::automatic, "auto"},
         {UnknownChoice::density, unknown_word(Unknown::density)},
         {UnknownChoice::gaussian_ratio, unknown_word(Unknown::gaussian_ratio)},
         {UnknownChoice::profile_ratio, unknown_word(Unknown::profile_ratio)}}};

    /// How the stationary solve (FokkerPlanckProblem::constrained_solve)
    /// solves the pinned operator of a local scene (no jump kernel, no gain
    /// term): UMFPACK's LU, or GMRES preconditioned by BoomerAMG or ILU(0)
    /// (PETSc and hypre, solver/iterative_solver.h), whose memory grows like
    /// the operator's and not like the LU's fill; automatic: iterative for a
    /// stationary task in d = 3 (faster and smaller at Q2-Q4, docs/
    /// benchmarks.md) or where the LU's estimate exceeds the memory budget,
    /// direct otherwise (FokkerPlanckProblem::check_memory).
    enum class StationarySolver
    {
      automatic,
      direct,
      iterative
    };
    static constexpr ChoiceTable<StationarySolver, 3> stationary_solver_words{
        {{StationarySolver::automatic, "auto"},
         {StationarySolver::direct, "direct"},
         {StationarySolver::iterative, "iterative"}}};

    unsigned int     degree            = 2;
    UnknownChoice    unknown           = UnknownChoice::automatic;
    StationarySolver stationary_solver = StationarySolver::automatic;

    static void
    declare_parameters(dealii::ParameterHandler &prm);
    void
    parse_parameters(dealii::ParameterHandler &prm);
  };

  /// The subsections Discretization and Resources are bases, not members:
  /// their fields (degree, unknown, memory_budget) read as the settings' own
  /// throughout the solver.
  struct FeSettings : DiscretizationSettings, ResourceSettings
  {
    kernels::PhysicalParameters physics;
    bool                        bath      = true;
    std::string                 gas_model = "langevin";
    InitialConditionSettings    initial;
    /// The run starts from the initial condition (a task that evolves in
    /// time): the automatic mesh then covers and resolves it too.
    bool         starts_from_initial_condition = true;
    MeshSettings mesh;
    /// Print a progress line on stderr during long phases (the jump-kernel
    /// assembly), every second on a terminal, every 5 s otherwise; the tasks
    /// set it from the run's progress setting.
    bool progress = false;
    /// The degree an error estimate's second solve will take on the same
    /// mesh (0: no estimate): the memory guard checks it before the run.
    unsigned int estimate_degree = 0;
    /// Sparse factorisations the solve will hold at once (the memory guard's
    /// count, solver/resources.h): an evolve's unless the caller knows it
    /// solves for the stationary state only (solve_scene does).
    unsigned int         held_factorizations = evolve_factorizations;
    TimeSteppingSettings time;
    /// The parsed handler (effects read their own subsections from it); null
    /// for settings built in code, whose effects then read their defaults.
    dealii::ParameterHandler *parameters = nullptr;

    /// Names of the effects that act, in registry order.
    std::vector<std::string>
    active_effects() const;

    /// Gas state (n, g2, chi, T_g) of the scene.
    kernels::GasState
    gas_state() const;

    /// The Langevin-limit theory of the active sources: the reference for
    /// scaling and for the exact Ornstein-Uhlenbeck comparisons.
    kernels::LangevinTheory
    reference_theory() const;
  };
} // namespace granbath
