// Boundary markers of the DEM boulders (physics/sph-dem.md section 10.2).
#include "debris/coupling/boulder_markers.hpp"

#include <algorithm>
#include <cmath>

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
  if (extent_.size() <= body) extent_.resize(body + 1, 0.0);
  for (const Vec3& r : offsets)
    extent_[body] = std::max(extent_[body], norm(r) + std::cbrt(volume));
  for (const Vec3& r : offsets) {
    body_.push_back(body);
    offset_.push_back(r);
    volume_.push_back(volume);
  }
}

namespace {

// Calls visit(row, x0, x1) for the rows of grid cells (y, z) and the cell range [x0, x1] along
// x that the box centre +- reach covers; clamped along closed axes, wrapped (and split in two
// where it crosses the period) along periodic ones.
template <typename Visit>
void for_each_row_near(const sph::GridGeometry& g, const Vec3& centre, double reach, bool round,
                       Visit&& visit) {
  std::array<long, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<long>(std::floor((centre[a] - reach - g.lower[a]) / g.cell_size[a]));
    hi[a] = static_cast<long>(std::floor((centre[a] + reach - g.lower[a]) / g.cell_size[a]));
    if (g.periodic[a]) {
      if (hi[a] - lo[a] + 1 >= g.cells[a]) lo[a] = 0, hi[a] = g.cells[a] - 1;
    } else {
      lo[a] = std::clamp(lo[a], 0L, static_cast<long>(g.cells[a] - 1));
      hi[a] = std::clamp(hi[a], 0L, static_cast<long>(g.cells[a] - 1));
    }
  }
  const auto wrap = [&](int a, long k) { return ((k % g.cells[a]) + g.cells[a]) % g.cells[a]; };
  const long nx = g.cells[0];
  for (long kz = lo[2]; kz <= hi[2]; ++kz) {
    for (long ky = lo[1]; ky <= hi[1]; ++ky) {
      const long row = (wrap(2, kz) * g.cells[1] + wrap(1, ky)) * nx;
      long x_lo = lo[0], x_hi = hi[0];
      if (round) {  // the cells within reach of the centre only (a ball, not its box)
        const auto gap = [&](int a, long k) {
          const double s = g.lower[a] + k * g.cell_size[a], t = s + g.cell_size[a];
          return centre[a] < s ? s - centre[a] : centre[a] > t ? centre[a] - t : 0.0;
        };
        const double dy = gap(1, ky), dz = gap(2, kz), rest = reach * reach - dy * dy - dz * dz;
        if (rest < 0) continue;
        const double half = std::sqrt(rest);
        x_lo = std::max(
            x_lo, static_cast<long>(std::floor((centre[0] - half - g.lower[0]) / g.cell_size[0])));
        x_hi = std::min(
            x_hi, static_cast<long>(std::floor((centre[0] + half - g.lower[0]) / g.cell_size[0])));
        if (x_lo > x_hi) continue;
      }
      const long x0 = wrap(0, x_lo), x1 = wrap(0, x_hi);
      if (!g.periodic[0] || x0 <= x1) {
        visit(row, x0, x1);
      } else {  // across the period
        visit(row, x0, nx - 1);
        visit(row, 0L, x1);
      }
    }
  }
}

}  // namespace

void BoulderMarkers::place(const sph::GridGeometry& grid, const std::vector<BodyPose>& poses,
                           double support) {
  const long n = static_cast<long>(size());
  std::vector<double> x(n), y(n), z(n);
  std::vector<Vec3> arm(n);
#pragma omp parallel for schedule(static)
  for (long k = 0; k < n; ++k) {
    const BodyPose& b = poses[body_[k]];
    arm[k] = dem::to_world(b.orientation, offset_[k]);
    Vec3 p = b.position + arm[k];
    for (int a = 0; a < 3; ++a) {
      if (grid.periodic[a]) p[a] = grid.wrap(a, p[a]);
    }
    x[k] = p[0];
    y[k] = p[1];
    z[k] = p[2];
  }
  // Sorted by (cell, index): the order of sph::sort_by_cell, at O(M log M).
  std::vector<std::uint32_t> key(n);
#pragma omp parallel for schedule(static)
  for (long k = 0; k < n; ++k) key[k] = grid.cell_of(x[k], y[k], z[k]);
  source_.resize(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) source_[k] = static_cast<std::uint32_t>(k);
  std::sort(source_.begin(), source_.end(), [&](std::uint32_t a, std::uint32_t b) {
    return key[a] != key[b] ? key[a] < key[b] : a < b;
  });
  std::vector<std::uint32_t> cell(n);
  for (long k = 0; k < n; ++k) cell[k] = key[source_[k]];
  // The cell ranges near each body: start[c] = the markers in cells before c, for every cell a
  // search from a group near the body may read (the body's extent + 2 supports + a group of
  // 3 cells + a cell); near_ on the cells such a group may start from (one support less).
  const std::size_t cells = static_cast<std::size_t>(grid.cell_count());
  if (cells_.start.size() != cells + 1) cells_.start.assign(cells + 1, 0);
  if (near_.size() != cells) near_.assign(cells, 0);
  for (std::uint32_t c : near_cells_) near_[c] = 0;
  near_cells_.clear();
  // A group's box reaches 3 cells along x and 1 along y and z from its first cell.
  const double group = std::hypot(3 * grid.cell_size[0], grid.cell_size[1], grid.cell_size[2]);
  for (std::size_t b = 0; b < poses.size() && b < extent_.size(); ++b) {
    Vec3 centre = poses[b].position;
    for (int a = 0; a < 3; ++a) {
      if (grid.periodic[a]) centre[a] = grid.wrap(a, centre[a]);
    }
    for_each_row_near(grid, centre, extent_[b] + 2 * support + group + grid.cell_size[0], false,
                      [&](long row, long x0, long x1) {
                        const long first = row + x0, last = row + x1 + 1;
                        auto it = std::lower_bound(cell.begin(), cell.end(),
                                                   static_cast<std::uint32_t>(first));
                        for (long c = first; c <= last; ++c) {
                          while (it != cell.end() && *it < static_cast<std::uint32_t>(c)) ++it;
                          cells_.start[c] = static_cast<std::uint32_t>(it - cell.begin());
                        }
                      });
    for_each_row_near(grid, centre, extent_[b] + support + group, true,
                      [&](long row, long x0, long x1) {
                        for (long c = row + x0; c <= row + x1; ++c) {
                          if (!near_[c]) near_cells_.push_back(static_cast<std::uint32_t>(c));
                          near_[c] = 1;
                        }
                      });
  }
  placed_.resize(static_cast<std::size_t>(n));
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
    placed_.x[k] = x[s];
    placed_.y[k] = y[s];
    placed_.z[k] = z[s];
    placed_.volume[k] = volume_[s];
    placed_.cell[k] = cell[k];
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
    const std::uint32_t b = body_[source_[k]];
    const Vec3 f{force_x[k], force_y[k], force_z[k]};
    force[b] += f;
    torque[b] += cross(arm_[k], f);  // T_B = sum (x_k - X_c) x f_k (section 10.1)
  }
}

std::size_t BoulderMarkers::bytes() const {
  return placed_.bytes() + near_.capacity() + near_cells_.capacity() * sizeof(std::uint32_t) +
         body_.capacity() * sizeof(std::uint32_t) + offset_.capacity() * sizeof(Vec3) +
         volume_.capacity() * sizeof(double) + cells_.start.capacity() * sizeof(std::uint32_t) +
         source_.capacity() * sizeof(std::uint32_t) + arm_.capacity() * sizeof(Vec3) +
         3 * acceleration_x_.capacity() * sizeof(double);
}

}  // namespace debris::coupling
