#include "settings.h"

#include <solver/effect_registry.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/utilities.h>

#include <algorithm>

namespace granbath
{
  std::vector<std::string>
  FeSettings::active_effects() const
  {
    std::vector<std::string> names;
    for (const auto &e : effect_registry())
      if ((e.slot == EffectSlot::bath && bath) ||
          (e.slot == EffectSlot::gas_model && gas_model == e.name))
        names.push_back(e.name);
    return names;
  }

  kernels::GasState
  FeSettings::gas_state() const
  {
    return kernels::gas_state(physics);
  }

  kernels::LangevinTheory
  FeSettings::reference_theory() const
  {
    return kernels::langevin_theory(physics, gas_state(), bath, gas_model != "none");
  }

  std::vector<double>
  get_vector(const dealii::ParameterHandler &prm, const std::string &name)
  {
    std::vector<double> v;
    for (const auto &part : dealii::Utilities::split_string_list(prm.get(name), ','))
      v.push_back(dealii::Utilities::string_to_double(part));
    return v;
  }

  void
  InitialConditionSettings::declare_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Initial condition");
    {
      prm.declare_entry("Type",
                        "gaussian",
                        Selection(choice_pattern(type_words)),
                        "'gaussian': isotropic Gaussian of the given temperature and "
                        "mean; 'function': the expression below (normalised to 1).");
      prm.declare_entry("Temperature",
                        "2",
                        Double(0),
                        "Temperature of the initial Gaussian, M <|V - mean|^2>/d "
                        "(energy units).");
      prm.declare_entry("Mean velocity",
                        "0, 0",
                        List(Double(), 2, 3, ","),
                        "Mean of the initial Gaussian (velocity units): d "
                        "components; two zeros mean rest in any d.");
      prm.declare_entry("Function expression",
                        "exp(-(vx^2+vy^2))",
                        dealii::Patterns::Anything(),
                        "muparser expression of vx, vy (and vz for d = 3; physical "
                        "velocity units), non-negative; normalised to unit mass on "
                        "the mesh.");
      prm.declare_entry("Function constants",
                        "",
                        dealii::Patterns::Anything(),
                        "Constants for the expression, e.g. 'a=1, b=2'.");
    }
    prm.leave_subsection();
  }

  void
  InitialConditionSettings::parse_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Initial condition");
    type                  = parse_choice(prm.get("Type"), type_words);
    temperature           = prm.get_double("Temperature");
    const auto components = get_vector(prm, "Mean velocity");
    mean                  = {{0.0, 0.0, 0.0}};
    std::copy(components.begin(), components.end(), mean.begin());
    mean_components = components.size();
    expression      = prm.get("Function expression");
    constants       = prm.get("Function constants");
    prm.leave_subsection();
  }

  void
  DiscretizationSettings::declare_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Discretization");
    {
      prm.declare_entry("Element degree",
                        "4",
                        Integer(1, 6),
                        "Polynomial degree p of the continuous Q_p elements.");
      prm.declare_entry("Unknown",
                        "auto",
                        Selection(choice_pattern(unknown_words)),
                        "What the FE field is: 'density' = P; 'gaussian-ratio' = "
                        "h = P/G with G the Langevin Gaussian of the scene (exact "
                        "discrete equilibrium for Ornstein-Uhlenbeck operators); "
                        "'profile-ratio' = h = P/w with w the zero-flux radial "
                        "profile of the effects' fluxes (the exact stationary "
                        "state of the kramers-moyal gas at u = 0, power-law "
                        "tails included; docs/theory.md, 'The unknown'); "
                        "'auto' = gaussian-ratio for bath, langevin and boltzmann "
                        "(Gaussian tails), profile-ratio for kramers-moyal; "
                        "density for a start too far from the stationary "
                        "state for either weight.");
      prm.declare_entry(
          "Stationary solver",
          "auto",
          Selection(choice_pattern(stationary_solver_words)),
          "How a stationary solve solves the pinned operator of a local scene "
          "(bath, langevin, kramers-moyal): 'direct' = UMFPACK's sparse LU; "
          "'iterative' = GMRES preconditioned by BoomerAMG (PETSc, hypre), "
          "whose memory grows like the operator's, where the LU's fill grows "
          "like n^(4/3) in 3D (5 GB per factorisation at 185193 dofs); 'auto' "
          "= iterative for a stationary task in 3D (faster and smaller at "
          "Q2-Q4) and wherever the memory guard's estimate with the LU "
          "exceeds Resources/Memory budget, direct otherwise. A jump kernel "
          "(boltzmann) always takes its near-field GMRES (docs/benchmarks.md, "
          "'Three dimensions: the FE solve').");
    }
    prm.leave_subsection();
  }

  void
  DiscretizationSettings::parse_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Discretization");
    degree  = prm.get_integer("Element degree");
    unknown = parse_choice(prm.get("Unknown"), unknown_words);
    stationary_solver =
        parse_choice(prm.get("Stationary solver"), stationary_solver_words);
    prm.leave_subsection();
  }

  void
  TimeSteppingSettings::declare_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Time stepping");
    {
      prm.declare_entry(
          "End time",
          "10",
          Double(0),
          "Final time in relaxation times M/Gamma of the reference theory.");
      prm.declare_entry("Output interval",
                        "0.5",
                        Double(0),
                        "Diagnostics cadence, in relaxation times; 0 = only the end.");
      prm.declare_entry("Method",
                        "implicit",
                        Selection(choice_pattern(method_words)),
                        "ARKODE method: 'implicit' = DIRK with the mass matrix and "
                        "preconditioned GMRES stage solves (stiff-safe); "
                        "'explicit' = ERK (cheap for coarse meshes only).");
      prm.declare_entry("Order",
                        "5",
                        Integer(2, 8),
                        "Order of the ARKODE method (implicit: 2-5, explicit: 2-8).");
      prm.declare_entry("Relative tolerance",
                        "1e-7",
                        Double(0),
                        "ARKODE relative local error tolerance.");
      prm.declare_entry("Absolute tolerance",
                        "1e-12",
                        Double(0),
                        "ARKODE absolute local error tolerance on the scaled density "
                        "P' = P v_s^2 (whose peak is about 1/(2 pi)).");
      prm.declare_entry(
          "Preconditioner",
          "auto",
          Selection(choice_pattern(preconditioner_words)),
          "Preconditioner of the GMRES stage solves: ILU(0) or a sparse "
          "direct (UMFPACK) factorisation of M - gamma K, or (near-field) "
          "the direct factorisation of its entries on the mesh's neighbour "
          "pattern only. 'auto': near-field for a jump kernel (boltzmann: "
          "its pattern reaches every cell within the kernel's reach), "
          "direct otherwise (its solves, the LU's two sweeps without "
          "iterative refinement, are 2.4-3.6x faster than ILU-GMRES on the "
          "Ornstein-Uhlenbeck bench, and ILU stalls on the tail-sized "
          "Kramers-Moyal meshes; docs/benchmarks.md, 'Stage solves').");
      prm.declare_entry(
          "Align steps",
          "true",
          Bool(),
          "Cut the steps before each output time into equal ones no longer "
          "than the controller's proposal, instead of a short last step: "
          "the steps of equal output intervals then repeat a few step "
          "sizes, whose stage factorisations are kept (docs/benchmarks.md, "
          "'Stage solves'). 'false': ARKODE's stop time alone.");
      prm.declare_entry(
          "Step controller",
          "i",
          Selection(choice_pattern(step_controller_words)),
          "Step-size controller: 'i' = the elementary controller with full "
          "gain, h e^(-1/(p+1)) for an embedding of order p (ramps up from "
          "the first step in fewer steps); 'pid' = ARKODE's default PID "
          "(0.58, 0.21, 0.1), reproduced: with 'Align steps = false' the "
          "run is ARKODE's own (docs/benchmarks.md, 'Step controller').");
      prm.declare_entry(
          "Maximum step",
          "20",
          Double(0),
          "Largest time step, in relaxation times M/Gamma; 0 = none. Near a "
          "stationary state the controller grows the step to hundreds of "
          "relaxation times, where the round-off of the stage solves leaves "
          "stiff components that the embedded error estimate sees at every "
          "smaller step, and ARKODE stops on repeated error-test failures "
          "(docs/stability.md, 'Long runs').");
    }
    prm.leave_subsection();
  }

  void
  TimeSteppingSettings::parse_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Time stepping");
    end_time           = prm.get_double("End time");
    output_interval    = prm.get_double("Output interval");
    method             = parse_choice(prm.get("Method"), method_words);
    order              = prm.get_integer("Order");
    relative_tolerance = prm.get_double("Relative tolerance");
    absolute_tolerance = prm.get_double("Absolute tolerance");
    preconditioner     = parse_choice(prm.get("Preconditioner"), preconditioner_words);
    align_steps        = prm.get_bool("Align steps");
    step_controller = parse_choice(prm.get("Step controller"), step_controller_words);
    max_step        = prm.get_double("Maximum step");
    prm.leave_subsection();
  }
} // namespace granbath
