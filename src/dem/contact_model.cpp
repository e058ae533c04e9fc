// The default DEM contact model (physics/sph-dem.md section 9.2).
#include "debris/dem/contact_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace debris::dem {

PairConstants hertz_constants(double young_1, double poisson_1, double young_2, double poisson_2,
                              double effective_radius, double effective_mass, double restitution,
                              double friction) {
  PairConstants c;
  c.model = NormalModel::hertz;
  // Y*, G* (section 9.3)
  c.effective_young =
      1.0 / ((1 - poisson_1 * poisson_1) / young_1 + (1 - poisson_2 * poisson_2) / young_2);
  c.effective_shear = 1.0 / (2 * (2 - poisson_1) * (1 + poisson_1) / young_1 +
                             2 * (2 - poisson_2) * (1 + poisson_2) / young_2);
  c.effective_radius = effective_radius;
  c.effective_mass = effective_mass;
  const double log_e = std::log(restitution);
  c.damping_ratio =
      std::abs(log_e) / std::sqrt(std::numbers::pi * std::numbers::pi + log_e * log_e);
  c.friction = friction;
  return c;
}

double harmonic_pair(double a, double b) { return a > 0 && b > 0 ? 2 * a * b / (a + b) : 0.0; }

double normal_damping_from_restitution(double normal_stiffness, double effective_mass,
                                       double restitution) {
  const double log_e = std::log(restitution);
  // G_n = 2 |ln e| sqrt(K_n m_e) / sqrt(pi^2 + ln^2 e) (section 9.2)
  return 2 * std::abs(log_e) * std::sqrt(normal_stiffness * effective_mass) /
         std::sqrt(std::numbers::pi * std::numbers::pi + log_e * log_e);
}

}  // namespace debris::dem
