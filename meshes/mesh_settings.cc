#include <meshes/mesh_settings.h>

#include <deal.II/base/parameter_handler.h>

namespace granbath
{
  void
  MeshSettings::declare_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Mesh");
    {
      prm.declare_entry("Domain half width",
                        "0",
                        Double(0),
                        "Half width of the square velocity domain, in reference "
                        "thermal speeds sqrt(T_ref/M) (T_ref: Langevin T_tr of the "
                        "active sources). 0 = automatic: covers 'Number of thermal "
                        "speeds' around both the stationary state and the initial "
                        "condition.");
      prm.declare_entry("Number of thermal speeds",
                        "8",
                        Double(1),
                        "Automatic sizing: half width in thermal speeds of the "
                        "stationary and initial distributions.");
      prm.declare_entry("Cells per thermal speed",
                        "1",
                        Double(0.01),
                        "Resolution of the mesh core, in cells per thermal speed: "
                        "the reference one, or that of a colder initial Gaussian.");
      prm.declare_entry("Core half width",
                        "0",
                        Double(0),
                        "Half width of the uniform core around the stationary mean, in "
                        "reference thermal speeds; 0 = automatic (see 'Core thermal "
                        "speeds').");
      prm.declare_entry("Core thermal speeds",
                        "5",
                        Double(0),
                        "Automatic core: covers this many thermal speeds of the "
                        "stationary and initial distributions; cells grow by 'Grading' "
                        "outside it. A value >= 'Number of thermal speeds' gives a "
                        "uniform mesh.");
      prm.declare_entry("Grading",
                        "1.3",
                        Double(1, 3),
                        "Growth ratio of successive cell widths outside the core.");
      prm.declare_entry(
          "Accept truncated domain",
          "false",
          Bool(),
          "With a user-set Domain half width, a run whose outer 20% of the "
          "domain holds more than 1e-6 of the probability or 3e-4 of the "
          "fourth moment fails (the answer carries a truncation error of "
          "that order); true turns that error into a warning. Automatic "
          "domains are sized by the code and only warn.");
      prm.declare_entry(
          "Adapt in time",
          "auto",
          Selection(choice_pattern(adapt_in_time_words)),
          "Task = evolve: split the evolution into stages, each on an automatic "
          "mesh designed from the measured mean and temperature of P at the stage "
          "start and their predicted values at its end, P projected between "
          "stages with its mass restored (docs/stability.md). auto = when the "
          "start is far from the stationary state: a Gaussian start whose static "
          "mesh core would be more than 3 times wider, per axis, than the "
          "stationary state's at the same cell width, no jump kernel and the "
          "automatic domain.");
    }
    prm.leave_subsection();
  }

  void
  MeshSettings::parse_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Mesh");
    half_width              = prm.get_double("Domain half width");
    n_sigmas                = prm.get_double("Number of thermal speeds");
    cells_per_thermal_speed = prm.get_double("Cells per thermal speed");
    core_half_width         = prm.get_double("Core half width");
    core_sigmas             = prm.get_double("Core thermal speeds");
    grading                 = prm.get_double("Grading");
    accept_truncated_domain = prm.get_bool("Accept truncated domain");
    adapt_in_time = parse_choice(prm.get("Adapt in time"), adapt_in_time_words);
    prm.leave_subsection();
  }
} // namespace granbath
