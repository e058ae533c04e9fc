#pragma once
// The linear sphere-sphere contact of contact_model.hpp without rolling resistance, for a
// block of candidate pairs at once, one pair per SIMD lane (physics/sph-dem.md section 9.2).
// The same arithmetic as sphere_sphere and contact_force, written branch-free so that the
// compiler vectorises it; DemSystem uses it for the sphere pairs of linear systems without
// rolling resistance, and contact_force for everything else.
#include <cstdint>

#include "debris/dem/bodies.hpp"
#include "debris/dem/contact_model.hpp"

namespace debris::dem {

// What every pair of the block reads: the spheres (arrays of Vec3 as 3 doubles each), the
// pairs (i, j interleaved; j >= spheres: a wall, left untouching) and their histories, and the
// constants of the linear model (G_n = m_e gamma_n when gamma_n > 0, else
// restitution_factor sqrt(K_n m_e); G_t = m_e gamma_t).
struct ContactBlockInput {
  const double *position, *velocity, *angular_velocity, *radius, *mass;
  const std::int32_t* fixed;  // 0 or 1 (32 bits: the lanes gather it)
  const std::uint32_t* pairs;
  const ContactHistory* history;
  std::uint32_t spheres;
  double normal_stiffness, tangential_stiffness, friction;
  double normal_damping_rate, restitution_factor, tangential_damping_rate;
  // Periods of the periodic axes (0 along closed ones): the minimum image.
  double period[3];
};

// The sphere fields of a ContactBlockInput from a sphere set, with `fixed` its fixity flags as
// 32-bit words (the rest is the caller's).
inline ContactBlockInput contact_block_spheres(const SphereSet& s, const std::int32_t* fixed) {
  ContactBlockInput in{};
  in.position = s.position.data()->data();
  in.velocity = s.velocity.data()->data();
  in.angular_velocity = s.angular_velocity.data()->data();
  in.radius = s.radius.data();
  in.mass = s.mass.data();
  in.fixed = fixed;
  in.spheres = static_cast<std::uint32_t>(s.size());
  return in;
}

inline constexpr int kContactBlock = 64;

// Per lane: whether the spheres touch, the force on sphere i (F), the torques on i and j
// (T_1 = r_1c x F, T_2 = -(r_2c x F)), and the updated tangential history and overlap.
struct ContactBlockOutput {
  double fx[kContactBlock], fy[kContactBlock], fz[kContactBlock];
  double t1x[kContactBlock], t1y[kContactBlock], t1z[kContactBlock];
  double t2x[kContactBlock], t2y[kContactBlock], t2z[kContactBlock];
  double hx[kContactBlock], hy[kContactBlock], hz[kContactBlock], overlap[kContactBlock];
  std::int64_t touching[kContactBlock];  // 0 or 1 (64 bits: one lane width for all outputs)
};

// The pairs first .. first + count - 1 (0 < count <= kContactBlock) over a step dt: lane k is
// pair first + k. Untouching pairs and wall pairs give zero loads and a zero history.
void linear_sphere_contacts(const ContactBlockInput& in, long first, int count, double dt,
                            ContactBlockOutput& out);

}  // namespace debris::dem
