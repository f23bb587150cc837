#include "bath.h"

#include <sstream>

namespace granbath::effects
{
  Bath::Bath(const EffectContext &context)
  {
    const auto &physics = context.physics;
    flux.drag_rate      = physics.bath_drag / physics.intruder_mass;
    flux.diffusion      = physics.bath_drag * physics.bath_temperature /
                     (physics.intruder_mass * physics.intruder_mass);
  }

  std::string
  Bath::name() const
  {
    return "bath";
  }

  std::string
  Bath::summary() const
  {
    std::ostringstream s;
    s << "bath: drag rate gamma_b/M = " << flux.drag_rate
      << ", diffusion gamma_b T_b/M^2 = " << flux.diffusion;
    return s.str();
  }
} // namespace granbath::effects
