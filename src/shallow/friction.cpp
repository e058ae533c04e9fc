// Limited Coulomb update (physics/depth-integrated.md section 3; Bouchut 2004).
#include "debris/shallow/friction.hpp"

#include <cmath>

namespace debris::shallow {

double friction_impulse(double delta_t, double tan_delta, double normal_stress) {
  return delta_t * tan_delta * normal_stress;  // Pi = Delta tan(delta) N_b (section 3)
}

Momentum coulomb_limited(double h, Momentum m, double impulse, double h_dry) {
  if (!(h >= h_dry) || h <= 0) return {};
  const double norm = std::hypot(m.hu, m.hv);
  if (norm <= impulse) return {};  // threshold not exceeded: exactly at rest (section 3)
  const double scale = 1.0 - impulse / norm;
  return {m.hu * scale, m.hv * scale};
}

}  // namespace debris::shallow
