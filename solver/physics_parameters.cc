#include "physics_parameters.h"

#include <solver/settings.h>

#include <deal.II/base/parameter_handler.h>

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
                        Integer(2, 2),
                        "Velocity-space dimension d (only 2 is implemented).");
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
                        "phi, area fraction of the gas, below 2D close packing "
                        "pi/(2 sqrt 3) = 0.9069; n = phi/(pi r^2).");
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
                        List(Double(), 2, 2, ","),
                        "u = (u_x, u_y), mean velocity of the Gaussian gas "
                        "(velocity units; the paper's appendix). Both gas models "
                        "honour it.");
    }
    prm.leave_subsection();
  }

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
    const auto u        = get_vector(prm, "Gas mean velocity");
    p.gas_mean_velocity = {{u[0], u[1], 0.0}};
    prm.leave_subsection();
    return p;
  }
} // namespace granbath
