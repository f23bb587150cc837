#pragma once
// A scene: everything a run needs, read from a deal.II .prm file.
//
// Validation happens in three layers (STYLE.md): patterns for single values
// (deal.II reports file, line, value and the expected pattern), each effect's
// own consistency, and the cross-effect checks of Scene::validate(). User
// mistakes throw with a message naming the parameter path, the value and the fix.

#include <kernels/gas.h>
#include <kernels/langevin.h>

#include <deal.II/base/parameter_handler.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace granbath
{
  enum class Task
  {
    evolve,
    stationary,
    monte_carlo,
    compare
  };

  enum class Unknown
  {
    density,       ///< the unknown is P
    gaussian_ratio ///< the unknown is h = P/G, G the scene's Langevin Gaussian
  };

  struct InitialConditionSettings
  {
    std::string           type        = "gaussian"; ///< gaussian | function
    double                temperature = 2.0;        ///< physical units
    std::array<double, 2> mean{{0.0, 0.0}};         ///< physical units
    std::string           expression;               ///< of vx, vy (physical)
    std::string           constants;
  };

  struct MeshSettings
  {
    double half_width;              ///< in reference thermal speeds; 0 = automatic
    double n_sigmas;                ///< automatic sizing: thermal speeds covered
    double cells_per_thermal_speed; ///< in the core of the mesh
    double grading;         ///< growth ratio of cells beyond the core (1 = uniform)
    double core_half_width; ///< uniform core; 0 = automatic
    double core_sigmas;     ///< automatic core: thermal speeds covered
  };

  struct TimeSteppingSettings
  {
    double       end_time;        ///< in relaxation times M/Gamma
    double       output_interval; ///< in relaxation times
    std::string  method;          ///< implicit | explicit
    unsigned int order;
    double       relative_tolerance;
    double       absolute_tolerance;
    std::string  preconditioner; ///< ilu | direct
  };

  struct OutputSettings
  {
    std::string directory;
    bool        snapshots;
    bool        progress;
  };

  /// A parsed and validated scene.
  struct Scene
  {
    std::string                 file;
    kernels::PhysicalParameters physics;
    bool                        bath      = true;
    std::string                 gas_model = "langevin";
    Task                        task      = Task::evolve;
    std::string                 task_name;
    InitialConditionSettings    initial;
    MeshSettings                mesh;
    unsigned int                degree = 2;
    std::string                 unknown_name;
    TimeSteppingSettings        time;
    OutputSettings              output;
    std::vector<std::string>    warnings;
    /// The parsed handler (effects read their own subsections from it).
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

    /// The unknown to solve for, resolving "auto" by gas model.
    Unknown
    unknown() const;
  };

  /// Declare every parameter (scene, effects, tasks) in \p prm.
  void
  declare_scene_parameters(dealii::ParameterHandler &prm);

  /// Read \p file into \p prm (already declared) and build the scene. Throws
  /// dealii::ExceptionBase with a user-facing message on bad input.
  Scene
  read_scene(dealii::ParameterHandler &prm, const std::string &file);

  /// Build the scene from an already parsed handler (tests use this).
  Scene
  parse_scene(dealii::ParameterHandler &prm);
} // namespace granbath
