#pragma once
// A DEM system of spheres and fixed plane walls: O(N) broad phase on a cell grid, the default
// contact with its histories, velocity-Verlet steps of 0.1 sqrt(m_min / K_n)
// (physics/sph-dem.md sections 9.1-9.4).
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "debris/dem/bodies.hpp"
#include "debris/dem/contact_model.hpp"

namespace debris::dem {

// An infinite plane through `point`; `normal` (unit) points to the side the spheres are on.
struct PlaneWall {
  Vec3 point{}, normal{0, 0, 1};
};

struct DemConfig {
  Vec3 gravity{0, 0, -9.81};
  NormalModel model = NormalModel::linear;
  double normal_stiffness = 0;  // linear: K_n of every sphere and wall (N/m), > 0
  // Hertz-Mindlin: E and nu of every sphere and wall, and the largest impact speed expected,
  // which sets dt = t_c / 40 (section 9.4).
  double young_modulus = 0, poisson_ratio = 0.3, impact_speed = 1.0;
  double restitution = 0.5;       // e, in (0, 1]
  double friction = 0.4;          // mu
  double tangential_ratio = 0.5;  // K_t / K_n
  double rolling_ratio = 0.12;    // K_r / K_t (section 9.2)
  double rolling_friction = 1.0;  // eta_r
  double step_factor = 0.1;       // linear: dt = step_factor sqrt(m_min / K_n) (section 9.4)
};

class DemSystem {
 public:
  // Throws std::invalid_argument for a stiffness, restitution or friction out of range.
  DemSystem(const DemConfig& config, SphereSet spheres, std::vector<PlaneWall> walls);

  double stable_time_step() const { return dt_; }
  void advance(double dt);

  const SphereSet& spheres() const { return spheres_; }
  SphereSet& spheres() { return spheres_; }
  double time() const { return time_; }
  long contact_count() const { return static_cast<long>(history_.size()); }
  // Translational plus rotational kinetic energy; potential -m g . x; the energy stored in the
  // normal, tangential and rolling springs of the current contacts.
  double kinetic_energy() const;
  double potential_energy() const;
  double elastic_energy() const;

 private:
  struct Pair {
    std::uint32_t i, j;  // j >= spheres: wall j - spheres
  };
  void find_pairs();
  void compute_loads(double dt);
  PairConstants constants(std::uint32_t i, std::uint32_t j) const;
  static std::uint64_t key(std::uint32_t i, std::uint32_t j) {
    return (static_cast<std::uint64_t>(i) << 32) | j;
  }

  DemConfig config_;
  SphereSet spheres_;
  std::vector<PlaneWall> walls_;
  double dt_ = 0, time_ = 0;
  std::vector<Pair> pairs_;  // candidate pairs of the current step
  std::unordered_map<std::uint64_t, ContactHistory> history_;
  struct Overlap {
    double normal, stiffness;
  };
  std::vector<Overlap> overlaps_;  // of the last load evaluation, for elastic_energy
};

}  // namespace debris::dem
