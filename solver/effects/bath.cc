#include "bath.h"

#include <sstream>

namespace granbath::effects
{
  template <int dim> Bath<dim>::Bath(const EffectContext &context)
  {
    const auto &physics  = context.physics;
    this->flux.drag_rate = physics.bath_drag / physics.intruder_mass;
    this->flux.diffusion = physics.bath_drag * physics.bath_temperature /
                           (physics.intruder_mass * physics.intruder_mass);
  }

  template <int dim>
  std::string
  Bath<dim>::name() const
  {
    return "bath";
  }

  template <int dim>
  std::string
  Bath<dim>::summary() const
  {
    std::ostringstream s;
    s << "bath: drag rate gamma_b/M = " << this->flux.drag_rate
      << ", diffusion gamma_b T_b/M^2 = " << this->flux.diffusion;
    return s.str();
  }

  template class Bath<2>;
  template class Bath<3>;
} // namespace granbath::effects
