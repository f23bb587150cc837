#include "physics_parameters.h"

#include <solver/settings.h>

#include <deal.II/base/parameter_handler.h>

#include <algorithm>

namespace granbath
{
  void
  declare_physics_parameters(dealii::ParameterHandler &prm)
  {
    using namespace dealii::Patterns;
    prm.enter_subsection("Physics");
    {
      prm.declare_entry("Dimension",
                        "2",
                        Integer(2, 3),
                        "Velocity-space dimension d: 2 (hard disks, the paper's "
                        "simulations) or 3 (hard spheres, docs/physics.md 'Three "
                        "dimensions'; so far Task = stationary and evolve with the "
                        "bath and every gas model, and Task = monte-carlo).");
      prm.declare_entry("Gas particle mass",
                        "1",
                        Double(0),
                        "m, mass of a gas grain (mass units; the paper uses m = 1).");
      prm.declare_entry("Gas particle radius",
                        "0.01",
                        Double(0),
                        "r, radius of a gas grain (length units).");
      prm.declare_entry("Intruder mass",
                        "100",
                        Double(0),
                        "M, mass of the intruder (same units as m); eps^2 = m/M.");
      prm.declare_entry("Intruder radius",
                        "0.01",
                        Double(0),
                        "R, radius of the intruder (length units).");
      prm.declare_entry("Restitution coefficient",
                        "0.8",
                        Double(0, 1),
                        "alpha in [0,1]: normal restitution of every collision.");
      prm.declare_entry("Packing fraction",
                        "0.00785",
                        Double(0, 1),
                        "phi, area (d = 2) or volume (d = 3) fraction of the gas, "
                        "below 2D close packing pi/(2 sqrt 3) = 0.9069, resp. 3D "
                        "random close packing 0.64; n = phi/(pi r^2), resp. "
                        "phi/((4/3) pi r^3).");
      prm.declare_entry("Bath temperature",
                        "1",
                        Double(0),
                        "T_b, temperature of the thermal bath (energy units).");
      prm.declare_entry("Bath drag",
                        "0.1",
                        Double(0),
                        "gamma_b, drag coefficient of the bath on every grain "
                        "(mass per time).");
      prm.declare_entry("Gas mean velocity",
                        "0, 0",
                        List(Double(), 2, 3, ","),
                        "u = (u_x, u_y) or, for d = 3, (u_x, u_y, u_z): mean "
                        "velocity of the Gaussian gas (velocity units; the "
                        "paper's appendix); two zeros mean rest in any d. Both "
                        "gas models honour it.");
    }
    prm.leave_subsection();
  }

  void
  check_velocity_components(const std::string         &what,
                            const std::vector<double> &components,
                            const unsigned int         dimension)
  {
    const bool at_rest = std::all_of(
        components.begin(), components.end(), [](const double u) { return u == 0; });
    AssertThrow(components.size() == dimension || (at_rest && components.size() == 2),
                dealii::ExcMessage(
                    what + " has " + std::to_string(components.size()) +
                    " components; Physics/Dimension = " + std::to_string(dimension) +
                    " needs " + std::to_string(dimension) + " (e.g. '" +
                    (dimension == 2 ? "0.1, 0" : "0.1, 0, 0") + "')."));
  }

  namespace
  {
    /// Physics/Gas mean velocity: its first d components (the rest zero).
    kernels::Vec<3>
    parse_gas_mean_velocity(const dealii::ParameterHandler &prm,
                            const unsigned int              dimension)
    {
      const std::vector<double> parts = get_vector(prm, "Gas mean velocity");
      check_velocity_components("Physics/Gas mean velocity = '" +
                                    prm.get("Gas mean velocity") + "'",
                                parts,
                                dimension);
      kernels::Vec<3> u{{0.0, 0.0, 0.0}};
      std::copy(parts.begin(), parts.end(), u.begin());
      return u;
    }
  } // namespace

  kernels::PhysicalParameters
  parse_physics_parameters(dealii::ParameterHandler &prm)
  {
    kernels::PhysicalParameters p;
    prm.enter_subsection("Physics");
    p.dimension         = prm.get_integer("Dimension");
    p.gas_mass          = prm.get_double("Gas particle mass");
    p.gas_radius        = prm.get_double("Gas particle radius");
    p.intruder_mass     = prm.get_double("Intruder mass");
    p.intruder_radius   = prm.get_double("Intruder radius");
    p.restitution       = prm.get_double("Restitution coefficient");
    p.packing_fraction  = prm.get_double("Packing fraction");
    p.bath_temperature  = prm.get_double("Bath temperature");
    p.bath_drag         = prm.get_double("Bath drag");
    p.gas_mean_velocity = parse_gas_mean_velocity(prm, p.dimension);
    prm.leave_subsection();
    return p;
  }
} // namespace granbath
