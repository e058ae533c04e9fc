#pragma once
// The linear sphere-sphere contact of contact_model.hpp without rolling resistance, for a
// block of candidate pairs at once, one pair per SIMD lane (physics/sph-dem.md section 9.2).
// The formulas of sphere_sphere and contact_force (the same to round-off), written branch-free
// so that the compiler vectorises them; DemSystem uses it for the sphere pairs of linear
// systems without rolling resistance, and contact_force for everything else.
#include <cstdint>
#include <vector>

#include "debris/dem/bodies.hpp"
#include "debris/dem/contact_model.hpp"

namespace debris::dem {

// A sphere as the contact blocks read it: three 32-byte records, each loaded with one
// instruction (and 8 spheres' turned into lanes by a transposition) where the lanes of a
// block would otherwise gather every value apart.
struct ContactSphere {
  alignas(32) double position_radius[4];  // x, y, z, R
  double velocity[4];                     // v, 0
  double spin[4];                         // omega, 0
};

// The spheres' current records (resized to the set).
void pack_contact_spheres(const SphereSet& s, std::vector<ContactSphere>& records);

// What every pair of the block reads: the spheres' records, the pairs (i, j interleaved; j >=
// spheres: a wall, left untouching), each pair's dampings G_n and G_t (DemSystem's pair
// constants), and the stiffnesses and friction of the linear model. The tangential springs of
// the pairs' histories (ContactHistories' arrays) are read and updated in place: those of the
// sphere pairs; a wall pair's are left to the caller. The overlaps of the histories are not
// kept: only the Hertz-Mindlin model reads them.
struct ContactBlockInput {
  const ContactSphere* spheres_state;
  const std::uint32_t* pairs;  // read as one 64-bit word per pair
  const double *normal_damping, *tangential_damping;
  double *tangential_x, *tangential_y, *tangential_z;
  std::uint32_t spheres;
  double normal_stiffness, tangential_stiffness, friction;
  // Periods of the periodic axes (0 along closed ones): the minimum image.
  double period[3];
};

inline constexpr int kContactBlock = 64;

// Per lane: whether the spheres touch, the force on sphere i (F) and the torques on i and j
// (T_1 = r_1c x F, T_2 = -(r_2c x F)).
struct ContactBlockOutput {
  double fx[kContactBlock], fy[kContactBlock], fz[kContactBlock];
  double t1x[kContactBlock], t1y[kContactBlock], t1z[kContactBlock];
  double t2x[kContactBlock], t2y[kContactBlock], t2z[kContactBlock];
  std::int64_t touching[kContactBlock];  // 0 or 1 (64 bits: one lane width for all outputs)
};

// The pairs first .. first + count - 1 (0 < count <= kContactBlock) over a step dt: lane k is
// pair first + k. Untouching pairs and wall pairs give zero loads; an untouching sphere pair's
// history becomes zero.
void linear_sphere_contacts(const ContactBlockInput& in, long first, int count, double dt,
                            ContactBlockOutput& out);

}  // namespace debris::dem
