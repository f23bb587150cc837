#pragma once
// What the FE layer needs to know of a scene: the physics, the effects that
// act, the initial condition, the mesh, the discretisation and the time
// stepping. The application layer (app/scene.h) fills it from a .prm file and
// adds what only it needs (task, output); the FE layer never sees those.

#include <kernels/gas.h>
#include <kernels/langevin.h>
#include <meshes/mesh_settings.h>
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
  struct InitialConditionSettings
  {
    std::string           type        = "gaussian"; ///< gaussian | function
    double                temperature = 2.0;        ///< physical units
    std::array<double, 2> mean{{0.0, 0.0}};         ///< physical units
    std::string           expression;               ///< of vx, vy (physical)
    std::string           constants;
  };

  struct TimeSteppingSettings
  {
    double       end_time;        ///< in relaxation times M/Gamma
    double       output_interval; ///< in relaxation times
    std::string  method;          ///< implicit | explicit
    unsigned int order;
    double       relative_tolerance;
    double       absolute_tolerance;
    /// ilu | direct | near-field | auto (FokkerPlanckProblem::time_settings() resolves
    /// it from the effects' properties).
    std::string preconditioner;
    /// Cut the steps before each output time into equal ones (no short
    /// last step with a factorisation of its own; solver/time_integrator.cc,
    /// AlignedSteps). Off: ARKODE's stop time alone.
    bool align_steps = true;
    /// i | pid: the step-size controller (solver/time_integrator.cc,
    /// AlignedSteps): the elementary controller with full gain, or ARKODE's
    /// default PID reproduced (with align_steps false: ARKODE's own run).
    std::string step_controller = "i";
    /// Largest step (scaled time: relaxation times); 0 = none. Steps of
    /// hundreds of relaxation times at a stationary state failed ARKODE's
    /// error test for every smaller step (docs/stability.md, "Long runs").
    double max_step = 20;
  };

  struct FeSettings
  {
    kernels::PhysicalParameters physics;
    bool                        bath      = true;
    std::string                 gas_model = "langevin";
    InitialConditionSettings    initial;
    /// The run starts from the initial condition (a task that evolves in
    /// time): the automatic mesh then covers and resolves it too.
    bool         starts_from_initial_condition = true;
    MeshSettings mesh;
    unsigned int degree = 2;
    std::string  unknown_name; ///< auto | density | gaussian-ratio | profile-ratio
    /// Print a progress line on stderr during long phases (the jump-kernel
    /// assembly), every second on a terminal, every 5 s otherwise; the tasks
    /// set it from the run's progress setting.
    bool progress = false;
    /// Bytes the problem may need (solver/resources.h), 0: unchecked; the tasks
    /// set it from Resources/Memory budget, with where it came from.
    double memory_budget = 0;
    /// The degree an error estimate's second solve will take on the same
    /// mesh (0: no estimate): the memory guard checks it before the run.
    unsigned int         estimate_degree = 0;
    std::string          memory_budget_origin;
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
