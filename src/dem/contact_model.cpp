// The default DEM contact model (physics/sph-dem.md section 9.2).
#include "debris/dem/contact_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace debris::dem {
namespace {

// xi without its normal part, rescaled to its old length: the spring follows the rotating
// tangent plane (section 9.2).
Vec3 onto_tangent_plane(const Vec3& spring, const Vec3& normal) {
  const double length2 = dot(spring, spring);
  if (!(length2 > 0)) return Vec3{};  // a new contact: nothing to turn
  const Vec3 projected = spring - dot(spring, normal) * normal;
  const double projected2 = dot(projected, projected);
  return projected2 > 0 ? std::sqrt(length2 / projected2) * projected : Vec3{};
}

// F = -K xi, and xi scaled back so that |F| <= limit (squared norms: a root only to cap).
Vec3 capped_spring_force(double stiffness, double limit, Vec3& spring) {
  Vec3 force = -stiffness * spring;
  const double magnitude2 = dot(force, force);
  if (magnitude2 > limit * limit) {
    spring = (limit / std::sqrt(magnitude2)) * spring;
    force = -stiffness * spring;
  }
  return force;
}

// F scaled to |F| <= limit.
Vec3 capped(const Vec3& force, double limit) {
  const double magnitude2 = dot(force, force);
  return magnitude2 > limit * limit ? (limit / std::sqrt(magnitude2)) * force : force;
}

}  // namespace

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

double normal_force(const PairConstants& c, double overlap, double normal_velocity) {
  if (c.model == NormalModel::hertz) {
    const double root = std::sqrt(c.effective_radius * overlap);
    const double stiffness = 2 * c.effective_young * root;  // S_n = 2 Y* sqrt(R* delta)
    // 2 sqrt(5/6) b sqrt(S_n m_e) (section 9.3; Tsuji et al. 1992)
    const double damping =
        2 * std::sqrt(5.0 / 6.0) * c.damping_ratio * std::sqrt(stiffness * c.effective_mass);
    // (4/3) Y* sqrt(R*) delta^(3/2) = (2/3) S_n delta
    return std::max(0.0, 2.0 / 3.0 * stiffness * overlap - damping * normal_velocity);
  }
  // F_n = max(0, K_n delta - G_n v_rel . n) (section 9.2); v_n < 0 while approaching.
  return std::max(0.0, c.normal_stiffness * overlap - c.normal_damping * normal_velocity);
}

Vec3 tangential_force(const PairConstants& c, const Vec3& normal, const Vec3& tangential_velocity,
                      double normal_force, double overlap, double previous_overlap, double dt,
                      Vec3& history) {
  history = onto_tangent_plane(history, normal);
  const double limit = c.friction * normal_force;
  if (c.model == NormalModel::hertz) {
    const double stiffness = 8 * c.effective_shear * std::sqrt(c.effective_radius * overlap);
    const double damping =
        2 * std::sqrt(5.0 / 6.0) * c.damping_ratio * std::sqrt(stiffness * c.effective_mass);
    if (overlap < previous_overlap) {
      history = std::sqrt(overlap / previous_overlap) * history;  // S_t ~ sqrt(delta)
    }
    history -= (stiffness * dt) * tangential_velocity;  // dF_t = -S_t v_t dt (section 9.3)
    const double elastic = norm(history);
    if (elastic > limit) history = (limit / elastic) * history;  // sliding: f at the limit
    return capped(history - damping * tangential_velocity, limit);
  }
  history += dt * tangential_velocity;  // xi += v_t dt (section 9.2)
  const Vec3 spring = capped_spring_force(c.tangential_stiffness, limit, history);
  return capped(spring - c.tangential_damping * tangential_velocity, limit);
}

Vec3 rolling_moment(const PairConstants& c, const ContactGeometry& g, const BodyMotion& b1,
                    const BodyMotion& b2, double normal_force, double dt, Vec3& spring) {
  if (c.rolling_stiffness <= 0) return {};
  // v_roll = R* (w_1 - w_2) x n (section 9.2)
  const Vec3 v_roll =
      g.effective_radius * cross(b1.angular_velocity - b2.angular_velocity, g.normal);
  spring = onto_tangent_plane(spring, g.normal) + dt * v_roll;
  const Vec3 f_roll = capped_spring_force(c.rolling_stiffness,
                                          c.rolling_friction * c.friction * normal_force, spring);
  return g.effective_radius * cross(g.normal, f_roll);  // M_1 = R* n x F_r
}

ContactResult contact_force(const PairConstants& c, const ContactGeometry& g, const BodyMotion& b1,
                            const BodyMotion& b2, double dt, ContactHistory& history) {
  // v_rel = (v_1 + w_1 x r_1c) - (v_2 + w_2 x r_2c), v_t = v_rel - (v_rel . n) n (section 9.2)
  const Vec3 v_rel = (b1.velocity + cross(b1.angular_velocity, g.arm_1)) -
                     (b2.velocity + cross(b2.angular_velocity, g.arm_2));
  const double v_n = dot(v_rel, g.normal);
  const Vec3 v_t = v_rel - v_n * g.normal;
  const double f_n = normal_force(c, g.overlap, v_n);
  const Vec3 f_t =
      tangential_force(c, g.normal, v_t, f_n, g.overlap, history.overlap, dt, history.tangential);
  history.overlap = g.overlap;
  const Vec3 m_roll = rolling_moment(c, g, b1, b2, f_n, dt, history.rolling);
  const Vec3 force = f_n * g.normal + f_t;
  // T_1 = r_1c x F_1 + M_1, T_2 = r_2c x F_2 + M_2 with F_2 = -F_1, M_2 = -M_1
  return {force, cross(g.arm_1, force) + m_roll, cross(g.arm_2, -force) - m_roll};
}

}  // namespace debris::dem
