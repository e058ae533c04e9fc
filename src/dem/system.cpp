// The DEM system (physics/sph-dem.md sections 9.1-9.4).
#include "debris/dem/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "debris/dem/contact_geometry.hpp"

namespace debris::dem {
namespace {

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("DEM: " + what); }

}  // namespace

DemSystem::DemSystem(const DemConfig& config, SphereSet spheres, std::vector<PlaneWall> walls)
    : config_(config), spheres_(std::move(spheres)), walls_(std::move(walls)) {
  if (config_.model == NormalModel::linear &&
      (!(config_.normal_stiffness > 0) || !std::isfinite(config_.normal_stiffness)))
    invalid("normal_stiffness must be finite and > 0");
  if (config_.model == NormalModel::hertz) {
    if (!(config_.young_modulus > 0) || !std::isfinite(config_.young_modulus))
      invalid("young_modulus must be finite and > 0");
    if (!(config_.poisson_ratio >= 0 && config_.poisson_ratio < 0.5))
      invalid("poisson_ratio must be in [0, 0.5)");
    if (!(config_.impact_speed > 0) || !std::isfinite(config_.impact_speed))
      invalid("impact_speed must be finite and > 0");
  }
  if (!(config_.restitution > 0 && config_.restitution <= 1))
    invalid("restitution must be in (0, 1]");
  if (!(config_.friction >= 0)) invalid("friction must be >= 0");
  for (PlaneWall& w : walls_) {
    const double n = norm(w.normal);
    if (!(n > 0)) invalid("a plane wall needs a non-zero normal");
    w.normal = (1.0 / n) * w.normal;
  }
  double m_min = std::numeric_limits<double>::infinity();
  double r_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < spheres_.size(); ++i) {
    m_min = std::min(m_min, spheres_.mass[i]);
    r_min = std::min(r_min, spheres_.radius[i]);
  }
  if (spheres_.size() == 0) {
    dt_ = 0;
  } else if (config_.model == NormalModel::hertz) {
    // t_c = 2.868 (m_e^2 / (R* Y*^2 v))^(1/5) for the lightest pair, dt = t_c / 40 (9.4)
    const double e = config_.young_modulus, nu = config_.poisson_ratio;
    const double y = 1.0 / (2 * (1 - nu * nu) / e), m_e = 0.5 * m_min, r_e = 0.5 * r_min;
    dt_ = 2.868 * std::pow(m_e * m_e / (r_e * y * y * config_.impact_speed), 0.2) / 40;
  } else {
    // dt = 0.1 sqrt(m_min / K_n) (section 9.4)
    dt_ = config_.step_factor * std::sqrt(m_min / config_.normal_stiffness);
  }
  compute_loads(0.0);
}

PairConstants DemSystem::constants(std::uint32_t i, std::uint32_t j) const {
  const double m_i = spheres_.mass[i];
  const bool wall = j >= spheres_.size();
  // m_e = m_1 m_2 / (m_1 + m_2); against a fixed wall the free body's mass (section 9.1)
  const double m_e = wall || spheres_.fixed[j] ? m_i
                     : spheres_.fixed[i]       ? spheres_.mass[j]
                                               : m_i * spheres_.mass[j] / (m_i + spheres_.mass[j]);
  if (config_.model == NormalModel::hertz) {
    // A wall: a flat body (R = inf) of the same material, so R* is the sphere's radius.
    const double r_e =
        wall ? spheres_.radius[i]
             : spheres_.radius[i] * spheres_.radius[j] / (spheres_.radius[i] + spheres_.radius[j]);
    const double e = config_.young_modulus, nu = config_.poisson_ratio;
    return hertz_constants(e, nu, e, nu, r_e, m_e, config_.restitution, config_.friction);
  }
  PairConstants c;
  c.normal_stiffness = config_.normal_stiffness;  // equal K_n: 2 K K / (K + K) = K
  c.normal_damping = normal_damping_from_restitution(c.normal_stiffness, m_e, config_.restitution);
  c.tangential_stiffness = config_.tangential_ratio * c.normal_stiffness;
  c.friction = config_.friction;
  c.rolling_stiffness = config_.rolling_ratio * c.tangential_stiffness;
  c.rolling_friction = config_.rolling_friction;
  return c;
}

void DemSystem::find_pairs() {
  // Broad phase: cells of the largest diameter over the spheres' bounding box, spheres sorted
  // by cell (counting sort); each sphere meets the later spheres of its 27 cells. O(N).
  pairs_.clear();
  const std::size_t n = spheres_.size();
  if (n == 0) return;
  Vec3 lo = spheres_.position[0], hi = lo;
  double r_max = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], spheres_.position[i][a]);
      hi[a] = std::max(hi[a], spheres_.position[i][a]);
    }
    r_max = std::max(r_max, spheres_.radius[i]);
  }
  double cell = 2 * r_max;
  std::array<long, 3> dims{};
  for (;;) {  // at most ~8 cells per sphere, however far the spheres spread
    for (int a = 0; a < 3; ++a) dims[a] = static_cast<long>((hi[a] - lo[a]) / cell) + 1;
    if (static_cast<double>(dims[0]) * dims[1] * dims[2] <= 8.0 * n + 27) break;
    cell *= 2;
  }
  const auto cell_of = [&](const Vec3& x, int a) {
    return std::min(dims[a] - 1, static_cast<long>((x[a] - lo[a]) / cell));
  };
  const auto flat = [&](long cx, long cy, long cz) { return (cz * dims[1] + cy) * dims[0] + cx; };
  const long cells = dims[0] * dims[1] * dims[2];
  std::vector<long> start(cells + 1, 0), order(n), own(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = spheres_.position[i];
    own[i] = flat(cell_of(x, 0), cell_of(x, 1), cell_of(x, 2));
    ++start[own[i] + 1];
  }
  for (long c = 0; c < cells; ++c) start[c + 1] += start[c];
  std::vector<long> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) order[fill[own[i]]++] = static_cast<long>(i);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = spheres_.position[i];
    const long cx = cell_of(x, 0), cy = cell_of(x, 1), cz = cell_of(x, 2);
    for (long z = std::max(0L, cz - 1); z <= std::min(dims[2] - 1, cz + 1); ++z) {
      for (long y = std::max(0L, cy - 1); y <= std::min(dims[1] - 1, cy + 1); ++y) {
        for (long xx = std::max(0L, cx - 1); xx <= std::min(dims[0] - 1, cx + 1); ++xx) {
          const long c = flat(xx, y, z);
          for (long k = start[c]; k < start[c + 1]; ++k) {
            const auto j = static_cast<std::size_t>(order[k]);
            if (j > i && !(spheres_.fixed[i] && spheres_.fixed[j])) {
              pairs_.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
            }
          }
        }
      }
    }
    for (std::size_t w = 0; w < walls_.size(); ++w) {
      if (!spheres_.fixed[i]) {
        pairs_.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n + w)});
      }
    }
  }
  // A fixed order, independent of the cell layout: the loads are summed in it.
  std::sort(pairs_.begin(), pairs_.end(),
            [](const Pair& a, const Pair& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
}

void DemSystem::compute_loads(double dt) {
  spheres_.reset_loads(config_.gravity);
  find_pairs();
  std::unordered_map<std::uint64_t, ContactHistory> kept;
  overlaps_.clear();
  const std::size_t n = spheres_.size();
  for (const Pair& p : pairs_) {
    const bool wall = p.j >= n;
    const auto g = wall ? sphere_plane(spheres_.position[p.i], spheres_.radius[p.i],
                                       walls_[p.j - n].point, walls_[p.j - n].normal)
                        : sphere_sphere(spheres_.position[p.i], spheres_.radius[p.i],
                                        spheres_.position[p.j], spheres_.radius[p.j]);
    if (!g) continue;  // a contact that has ended forgets its history
    const PairConstants c = constants(p.i, p.j);
    const auto old = history_.find(key(p.i, p.j));
    ContactHistory h = old != history_.end() ? old->second : ContactHistory{};
    const BodyMotion b1{spheres_.velocity[p.i], spheres_.angular_velocity[p.i]};
    const BodyMotion b2 =
        wall ? BodyMotion{} : BodyMotion{spheres_.velocity[p.j], spheres_.angular_velocity[p.j]};
    const ContactResult r = contact_force(c, *g, b1, b2, dt, h);
    spheres_.force[p.i] += r.force;
    spheres_.torque[p.i] += r.torque_1;
    if (!wall && !spheres_.fixed[p.j]) {
      spheres_.force[p.j] -= r.force;
      spheres_.torque[p.j] += r.torque_2;
    }
    kept.emplace(key(p.i, p.j), h);
    // Normal spring energy: 1/2 K_n delta^2, or (8/15) Y* sqrt(R*) delta^(5/2) for Hertz,
    // written as 1/2 k delta^2 with k = (16/15) Y* sqrt(R* delta).
    const double k_normal =
        c.model == NormalModel::hertz
            ? 16.0 / 15.0 * c.effective_young * std::sqrt(c.effective_radius * g->overlap)
            : c.normal_stiffness;
    overlaps_.push_back({g->overlap, k_normal});
    // The springs' energy: 1/2 K_t |xi|^2 + 1/2 K_r |xi_r|^2, as an overlap-like entry each.
    if (c.model == NormalModel::hertz) {  // the history is the force f: |f|^2 / (2 S_t)
      const double s_t = 8 * c.effective_shear * std::sqrt(c.effective_radius * g->overlap);
      overlaps_.push_back({norm(h.tangential) / s_t, s_t});
    } else {
      overlaps_.push_back({norm(h.tangential), c.tangential_stiffness});
    }
    overlaps_.push_back({norm(h.rolling), c.rolling_stiffness});
  }
  history_ = std::move(kept);
}

void DemSystem::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) invalid("time step must be finite and > 0");
  first_half_step(spheres_, dt);
  compute_loads(dt);
  second_half_step(spheres_, dt);
  time_ += dt;
}

double DemSystem::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < spheres_.size(); ++i) {
    e +=
        0.5 * spheres_.mass[i] * dot(spheres_.velocity[i], spheres_.velocity[i]) +
        0.5 * spheres_.inertia[i] * dot(spheres_.angular_velocity[i], spheres_.angular_velocity[i]);
  }
  return e;
}

double DemSystem::potential_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < spheres_.size(); ++i) {
    e -= spheres_.mass[i] * dot(config_.gravity, spheres_.position[i]);
  }
  return e;
}

double DemSystem::elastic_energy() const {
  double e = 0;
  for (const Overlap& o : overlaps_) e += 0.5 * o.stiffness * o.normal * o.normal;
  return e;
}

}  // namespace debris::dem
