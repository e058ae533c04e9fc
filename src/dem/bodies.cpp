// DEM spheres and their time integration (physics/sph-dem.md sections 9.1, 9.4).
#include "debris/dem/bodies.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace debris::dem {

std::size_t SphereSet::add(const Vec3& centre, double r, double density, bool is_fixed) {
  if (!(r > 0) || !std::isfinite(r)) throw std::invalid_argument("sphere radius must be > 0");
  if (!(density > 0) || !std::isfinite(density)) {
    throw std::invalid_argument("sphere density must be > 0");
  }
  const double m = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  position.push_back(centre);
  velocity.push_back({});
  angular_velocity.push_back({});
  force.push_back({});
  torque.push_back({});
  orientation.push_back({1, 0, 0, 0});
  radius.push_back(r);
  mass.push_back(m);
  inertia.push_back(0.4 * m * r * r);  // I = (2/5) M R^2 (section 9.1)
  fixed.push_back(is_fixed ? 1 : 0);
  return size() - 1;
}

void SphereSet::reset_loads(const Vec3& gravity) {
  for (std::size_t i = 0; i < size(); ++i) {
    force[i] = fixed[i] ? Vec3{} : mass[i] * gravity;
    torque[i] = {};
  }
}

Vec3 to_world(const Quaternion& q, const Vec3& r) {
  const Vec3 v{q[1], q[2], q[3]};
  const Vec3 t = 2.0 * cross(v, r);  // Q r = r + w t + v x t, t = 2 v x r
  return r + q[0] * t + cross(v, t);
}

Quaternion rotate(const Quaternion& q, const Vec3& w, double dt) {
  const double speed2 = dot(w, w);
  if (!(speed2 > 0)) return q;
  // r = (cos a, sin a w/|w|), a = |w| dt / 2. Below a = 1e-2 (every DEM step: dt is a small
  // part of a contact time) by the Taylor series, whose first omitted terms are below 2e-16
  // relative there: cos a = 1 - a^2/2 + a^4/24 - a^6/720, sin a / a = 1 - a^2/6 + a^4/120.
  const double half2 = 0.25 * speed2 * dt * dt;
  double c, s;  // cos a and sin a / |w|
  if (half2 < 1e-4) {
    // Products by the reciprocals (no division on this path).
    c = 1 - 0.5 * half2 * (1 - (1.0 / 12) * half2 * (1 - (1.0 / 30) * half2));
    s = 0.5 * dt * (1 - (1.0 / 6) * half2 * (1 - (1.0 / 20) * half2));
  } else {
    const double speed = std::sqrt(speed2), half = 0.5 * speed * dt;
    c = std::cos(half);
    s = std::sin(half) / speed;
  }
  const Quaternion r{c, s * w[0], s * w[1], s * w[2]};
  // q (x) r, Hamilton product
  Quaternion p{q[0] * r[0] - q[1] * r[1] - q[2] * r[2] - q[3] * r[3],
               q[0] * r[1] + q[1] * r[0] + q[2] * r[3] - q[3] * r[2],
               q[0] * r[2] - q[1] * r[3] + q[2] * r[0] + q[3] * r[1],
               q[0] * r[3] + q[1] * r[2] - q[2] * r[1] + q[3] * r[0]};
  // Back to unit length: |p|^2 = 1 + e with e at round-off, so one Newton step for
  // 1/sqrt(1 + e), (3 - |p|^2)/2, is exact to O(e^2) without a root or a division.
  const double length2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3];
  const double inverse_length =
      std::abs(length2 - 1) < 1e-8 ? 0.5 * (3.0 - length2) : 1.0 / std::sqrt(length2);
  for (double& component : p) component *= inverse_length;
  return p;
}

namespace {

// v += dt/2 F/m, w += dt/2 T/I (section 9.4).
void half_kick(SphereSet& s, long i, double dt) {
  s.velocity[i] += (0.5 * dt / s.mass[i]) * s.force[i];
  s.angular_velocity[i] += (0.5 * dt / s.inertia[i]) * s.torque[i];
}

}  // namespace

void first_half_step(SphereSet& s, double dt) {
  const long n = static_cast<long>(s.size());
#pragma omp parallel for schedule(static) if (n > 1024)
  for (long i = 0; i < n; ++i) {
    if (s.fixed[i]) continue;
    half_kick(s, i, dt);
    s.position[i] += dt * s.velocity[i];
    s.orientation[i] = rotate(s.orientation[i], s.angular_velocity[i], dt);
  }
}

void second_half_step(SphereSet& s, double dt) {
  const long n = static_cast<long>(s.size());
#pragma omp parallel for schedule(static) if (n > 1024)
  for (long i = 0; i < n; ++i) {
    if (!s.fixed[i]) half_kick(s, i, dt);
  }
}

}  // namespace debris::dem
