// Boundary markers of the DEM boulders (physics/sph-dem.md section 10.2).
#include "debris/coupling/boulder_markers.hpp"

#include <algorithm>
#include <cmath>

#include "debris/sph/fluid_forces.hpp"

namespace debris::coupling {

using namespace dem;  // Vec3 arithmetic (std::array: no argument-dependent lookup)

std::vector<Vec3> sphere_marker_offsets(const Vec3& centre, double radius, double dx, int layers,
                                        const Vec3& lattice_point) {
  std::vector<Vec3> offsets;
  const double inner = radius - layers * dx;
  // Lattice indices k with lattice_point + k dx within the sphere's bounding box.
  std::array<long, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<long>(std::floor((centre[a] - radius - lattice_point[a]) / dx));
    hi[a] = static_cast<long>(std::ceil((centre[a] + radius - lattice_point[a]) / dx));
  }
  for (long k = lo[2]; k <= hi[2]; ++k) {
    for (long j = lo[1]; j <= hi[1]; ++j) {
      for (long i = lo[0]; i <= hi[0]; ++i) {
        const Vec3 p{lattice_point[0] + i * dx, lattice_point[1] + j * dx,
                     lattice_point[2] + k * dx};
        const Vec3 r = p - centre;
        const double d = norm(r);
        if (d < radius && d >= inner) offsets.push_back(r);
      }
    }
  }
  return offsets;
}

void BoulderMarkers::add_body(std::uint32_t body, const std::vector<Vec3>& offsets, double volume) {
  for (const Vec3& r : offsets) {
    body_.push_back(body);
    offset_.push_back(r);
    volume_.push_back(volume);
  }
}

void BoulderMarkers::place(const sph::GridGeometry& grid, const std::vector<BodyPose>& poses,
                           double support) {
  const long n = static_cast<long>(size());
  // Each body's centre wrapped into the grid.
  std::vector<Vec3>& centre = centres_;
  centre.resize(poses.size());
  for (std::size_t b = 0; b < poses.size(); ++b) {
    centre[b] = poses[b].position;
    for (int a = 0; a < 3; ++a) {
      if (grid.periodic[a]) centre[b][a] = grid.wrap(a, centre[b][a]);
    }
  }
  // x_k = X + Q r_k about the wrapped centre (the body grids' positions).
  std::vector<double> x(n), y(n), z(n);
  std::vector<Vec3> arm(n);
#pragma omp parallel for schedule(static)
  for (long k = 0; k < n; ++k) {
    arm[k] = dem::to_world(poses[body_[k]].orientation, offset_[k]);
    const Vec3 p = centre[body_[k]] + arm[k];
    x[k] = p[0];
    y[k] = p[1];
    z[k] = p[2];
  }
  source_ = grids_.sort(grid, body_, x, y, z, poses.size(), support,
                        static_cast<int>(sph::kBodySpanCells));
  placed_.resize(static_cast<std::size_t>(n));
  placed_body_.resize(static_cast<std::size_t>(n));
  arm_.resize(static_cast<std::size_t>(n));
  acceleration_x_.resize(n);
  acceleration_y_.resize(n);
  acceleration_z_.resize(n);
  double v2 = 0;
#pragma omp parallel for schedule(static) reduction(max : v2)
  for (long k = 0; k < n; ++k) {
    const std::uint32_t s = source_[k];
    const BodyPose& b = poses[body_[s]];
    const Vec3& r = arm[s];
    Vec3 p{x[s], y[s], z[s]};
    for (int a = 0; a < 3; ++a) {
      if (grid.periodic[a]) p[a] = grid.wrap(a, p[a]);
    }
    placed_.x[k] = p[0];
    placed_.y[k] = p[1];
    placed_.z[k] = p[2];
    placed_.volume[k] = volume_[s];
    placed_.cell[k] = grid.cell_of(p[0], p[1], p[2]);
    placed_body_[k] = body_[s];
    arm_[k] = r;
    // v_k = V + w x r, a_k = A + alpha x r + w x (w x r) (section 10.2)
    const Vec3 v = b.velocity + cross(b.angular_velocity, r);
    const Vec3 a = b.acceleration + cross(b.angular_acceleration, r) +
                   cross(b.angular_velocity, cross(b.angular_velocity, r));
    placed_.wall_vx[k] = v[0];
    placed_.wall_vy[k] = v[1];
    placed_.wall_vz[k] = v[2];
    acceleration_x_[k] = a[0];
    acceleration_y_[k] = a[1];
    acceleration_z_[k] = a[2];
    v2 = std::max(v2, dot(v, v));
  }
  max_speed_ = std::sqrt(v2);
}

void BoulderMarkers::body_loads(const std::vector<double>& force_x,
                                const std::vector<double>& force_y,
                                const std::vector<double>& force_z, std::size_t bodies,
                                std::vector<Vec3>& force, std::vector<Vec3>& torque) const {
  force.assign(bodies, Vec3{});
  torque.assign(bodies, Vec3{});
  // Serial, in placed order: the same sums for any thread count.
  for (std::size_t k = 0; k < placed_.size(); ++k) {
    const std::uint32_t b = placed_body_[k];
    const Vec3 f{force_x[k], force_y[k], force_z[k]};
    force[b] += f;
    torque[b] += cross(arm_[k], f);  // T_B = sum (x_k - X_c) x f_k (section 10.1)
  }
}

std::size_t BoulderMarkers::bytes() const {
  return placed_.bytes() + grids_.bytes() + body_.capacity() * sizeof(std::uint32_t) +
         offset_.capacity() * sizeof(Vec3) + volume_.capacity() * sizeof(double) +
         (source_.capacity() + placed_body_.capacity()) * sizeof(std::uint32_t) +
         (arm_.capacity() + centres_.capacity()) * sizeof(Vec3) +
         3 * acceleration_x_.capacity() * sizeof(double);
}

}  // namespace debris::coupling
