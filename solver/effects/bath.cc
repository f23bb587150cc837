#include "bath.h"

#include <sstream>

namespace granbath::effects
{
  Bath::Bath(const EffectContext &context)
      : drag_rate(context.physics.bath_drag / context.physics.intruder_mass),
        diffusion(context.physics.bath_drag * context.physics.bath_temperature /
                  (context.physics.intruder_mass * context.physics.intruder_mass))
  {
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
    s << "bath: drag rate gamma_b/M = " << drag_rate
      << ", diffusion gamma_b T_b/M^2 = " << diffusion;
    return s.str();
  }

  double
  Bath::energy_rate(const Vec2 &velocity) const
  {
    const double v2 = velocity[0] * velocity[0] + velocity[1] * velocity[1];
    return -2.0 * drag_rate * v2 + 2.0 * 2.0 * diffusion;
  }

  void
  Bath::add_flux_coefficients(const std::vector<Vec2> &velocities,
                              FluxCoefficients        &c) const
  {
    for (std::size_t q = 0; q < velocities.size(); ++q)
      for (unsigned int i = 0; i < 2; ++i)
      {
        c.drift[q][i] -= drag_rate * velocities[q][i];
        c.diffusion[q][i][i] += diffusion;
      }
  }
} // namespace granbath::effects
