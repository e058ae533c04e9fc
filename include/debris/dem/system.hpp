#pragma once
// A DEM system of spheres and fixed plane walls (physics/sph-dem.md sections 9.1-9.4): a
// candidate-pair list within the contact distance plus a skin, rebuilt on a cell grid (O(N))
// once a sphere may have moved half the skin; contact histories carried across rebuilds;
// pair loads evaluated in parallel, each once, and gathered per sphere in a fixed order, so
// results do not depend on the thread count; periodic axes by the minimum image; velocity
// Verlet steps of 0.1 sqrt(m_min / K_n) (linear) or t_c / 40 (Hertz).
#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "debris/dem/bodies.hpp"
#include "debris/dem/contact_block.hpp"
#include "debris/dem/contact_model.hpp"
#include "debris/io/checkpoint.hpp"

namespace debris::dem {

// An infinite plane through `point`; `normal` (unit) points to the side the spheres are on.
struct PlaneWall {
  Vec3 point{}, normal{0, 0, 1};
  // The wall's mu against the spheres (section 9.2: "or the wall's mu"); unset: the system's.
  std::optional<double> friction = std::nullopt;
};

// A triangle of a wall surface (a flume, the terrain) with a halo of thickness R_h around it
// (sphero-polyhedra, section 9.1). Triangles with the same `surface` form one surface, against
// which a sphere has its face contacts, and those of its edge and vertex contacts that stand
// out, by more than a quarter of the halo, of the tangent plane of every contact kept before
// them (its faces, then deeper edges and vertices): a crest beside the face it rests on. A
// sphere on a flat mesh is not pushed twice at a shared edge or vertex, nor by a neighbour's
// edge in the plane of its face.
struct TriangleWall {
  Vec3 a{}, b{}, c{};
  double halo = 0;
  std::uint32_t surface = 0;
  std::optional<double> friction = std::nullopt;  // as PlaneWall's
};

// A finite segment with a halo: a capsule of radius R_h.
struct SegmentWall {
  Vec3 a{}, b{};
  double halo = 0;
  std::optional<double> friction = std::nullopt;  // as PlaneWall's
};

// Every wall of a system; a pair's wall index runs through the planes, then the triangles,
// then the segments.
struct Walls {
  Walls() = default;
  Walls(std::vector<PlaneWall> p) : planes(std::move(p)) {}  // NOLINT: planes only
  std::vector<PlaneWall> planes;
  std::vector<TriangleWall> triangles;
  std::vector<SegmentWall> segments;
};

struct DemConfig {
  Vec3 gravity{0, 0, -9.81};
  NormalModel model = NormalModel::linear;
  // Linear: K_n of every sphere and wall (N/m); 0: the project default of section 9.2, K_n =
  // m_e (v_imp / (0.01 R*))^2 for the lightest pair at `impact_speed` (peak overlap 1% of R*).
  double normal_stiffness = 0;
  // Hertz-Mindlin: E and nu of every sphere and wall. The largest impact speed expected sets
  // dt = t_c / 40 (Hertz, section 9.4) or the default K_n (linear).
  double young_modulus = 0, poisson_ratio = 0.3, impact_speed = 1.0;
  double restitution = 0.5;            // e, in (0, 1]; sets G_n unless normal_damping_rate > 0
  double normal_damping_rate = 0;      // gamma_n (1/s): G_n = m_e gamma_n (LAMMPS' Hooke form)
  double tangential_damping_rate = 0;  // gamma_t (1/s): G_t = m_e gamma_t; 0 by default
  double friction = 0.4;               // mu
  double tangential_ratio = 0.5;       // K_t / K_n
  double rolling_ratio = 0.12;         // K_r / K_t (section 9.2); 0: no rolling resistance
  double rolling_friction = 1.0;       // eta_r
  double step_factor = 0.1;            // linear: dt = step_factor sqrt(m_min / K_n) (section 9.4)
  double skin = 0;                     // pair-list skin (m); 0: a tenth of the smallest diameter
  std::array<bool, 3> periodic{};      // periodic axes, over [box_lower, box_upper)
  bool record_wall_impulse = false;    // accumulate the walls' impulse on the spheres
  Vec3 box_lower{}, box_upper{};
};

class DemSystem {
 public:
  // Throws std::invalid_argument for a stiffness, restitution, friction (the system's or a
  // wall's) or box out of range.
  DemSystem(const DemConfig& config, SphereSet spheres, Walls walls);

  double stable_time_step() const { return dt_; }
  double normal_stiffness() const { return base_.normal_stiffness; }
  void advance(double dt);
  // Loads from outside the DEM (the SPH force and torque on each sphere, section 10.4), held
  // over the following steps and added to the contacts and gravity of free spheres; one per
  // sphere. Replaces the previous ones in the current loads too.
  void set_external_loads(const std::vector<Vec3>& force, const std::vector<Vec3>& torque);
  // Holds sphere i where it is from now on: fixed, at rest (a sphere that has left the domain).
  void hold(std::size_t i);

  const SphereSet& spheres() const { return spheres_; }
  const Walls& walls() const { return walls_; }
  double time() const { return time_; }
  long contact_count() const;
  long pair_list_builds() const { return builds_; }
  // Translational plus rotational kinetic energy; potential -m g . x; the energy stored in the
  // normal, tangential and rolling springs of the current contacts.
  double kinetic_energy() const;
  double potential_energy() const;
  double elastic_energy() const;
  // From the loads of the last step: the contact force on each sphere (its pairs only: its
  // summed force less gravity and the external force), and the force the spheres exert on
  // each wall.
  std::vector<Vec3> contact_forces() const;
  std::vector<Vec3> wall_forces() const;
  // Planes, triangles and segments (wall_forces' order).
  // With record_wall_impulse: the impulse the walls have given the spheres so far, as velocity
  // Verlet applies it (dt/2 of the wall forces before and after each step).
  const Vec3& wall_impulse() const { return wall_impulse_; }
  std::size_t wall_count() const {
    return walls_.planes.size() + walls_.triangles.size() + walls_.segments.size();
  }
  // Checkpoint entries "dem/...": the spheres, pair list, contact histories and last loads, the
  // held external loads, the positions of the last pair-list build and time; load_state restores
  // them into a system built from the same configuration (std::runtime_error when the sphere count
  // differs).
  void save_state(io::CheckpointWriter& out) const;
  void load_state(const io::CheckpointReader& in);

 private:
  struct Pair {
    std::uint32_t i, j;  // j >= number of spheres: wall j - spheres
  };
  void build_pairs();
  void compute_loads(double dt);
  // compute_loads' first pass: each sphere's gravity, external loads and its pairs as the first
  // body, and the second bodies' loads stored; any model, or in blocks of pairs for the linear
  // model without rolling resistance (contact_block.hpp).
  void compute_first_body_loads(double dt);
  void compute_first_body_loads_in_blocks(double dt);
  // Inlined: the pair loops keep the sums in registers.
  [[gnu::always_inline]] inline void start_loads(long i, Vec3& force, Vec3& torque) const;
  [[gnu::always_inline]] inline void store_loads(long i, const Vec3& force, const Vec3& torque);
  // Sphere j's loads as the second body, from its slots up to `end` (second_start_[j + 1]:
  // all), added to `force` and `torque` in slot order.
  [[gnu::always_inline]] inline void add_second_body_loads(long j, long end, Vec3& force,
                                                           Vec3& torque) const;
  // The spheres' chunks of compute_first_body_loads_in_blocks, from their number only: at least
  // 4096 spheres, and at most 64 chunks.
  static long chunk_size(long spheres) { return std::max<long>(4096, (spheres + 63) / 64); }
  [[gnu::always_inline]] inline std::optional<ContactResult> pair_load(long p, const BodyMotion& b1,
                                                                       double dt,
                                                                       bool any_suppressed);
  void wrap(Vec3& x) const;
  Vec3 separation(const Vec3& a, const Vec3& b) const;  // a - b, minimum image
  // The pair's constants: the model's (base_) with the pair's m_e, R* and G_n.
  [[gnu::always_inline]] inline PairConstants constants(std::uint32_t i, std::uint32_t j) const;
  std::optional<ContactGeometry> geometry(const Pair& pair) const;
  // Two spheres (pair.j < number of spheres); defined beside the pair loop, which inlines it.
  [[gnu::always_inline]] inline std::optional<ContactGeometry> sphere_pair(const Pair& pair) const;

  DemConfig config_;
  SphereSet spheres_;
  Walls walls_;
  // Per triangle: its bounding box grown by its halo (broad phase).
  std::vector<std::array<Vec3, 2>> triangle_box_;
  // Per pair: a triangle contact that the one-contact-per-surface rule drops this step.
  std::vector<unsigned char> suppressed_;
  void suppress_duplicate_triangle_contacts();
  double dt_ = 0, time_ = 0, skin_ = 0;
  std::vector<Vec3> built_at_;  // the positions at the last pair-list build
  long builds_ = 0;
  // The candidate pairs, sorted by (i, j), with their constants, histories and last loads.
  std::vector<Pair> pairs_;
  PairConstants base_;
  double restitution_factor_ = 0;  // 2 |ln e| / sqrt(pi^2 + ln^2 e)
  ContactHistories history_;
  std::vector<unsigned char> touching_;
  // What the second body of each pair (sphere j or the wall) receives: -F and T_2, per pair,
  // stored in pair order as the pairs are computed (the first body sums its share then); the
  // contact blocks store only the wall pairs' and those across chunks of spheres. The slots
  // list the pairs of each sphere as the second body side by side (sphere order, then pair
  // order), then the wall pairs: each sphere reads its own there.
  struct SecondLoad {
    Vec3 force{}, torque{};
  };
  std::vector<SecondLoad> loads_;
  std::vector<std::uint32_t> slot_pairs_;  // per slot: the pair
  std::vector<Vec3> external_force_, external_torque_;
  // The contact blocks' input: the spheres' records, and each pair's G_n and G_t.
  std::vector<ContactSphere> contact_spheres_;
  std::vector<double> pair_normal_damping_, pair_tangential_damping_;
  // Per wall (wall_forces' order): its own mu, if it has one (wall pairs go through
  // constants() on either path).
  std::vector<std::optional<double>> wall_friction_;
  // Whether the sphere pairs go through the contact blocks: the linear model without rolling
  // resistance.
  bool in_blocks() const {
    return base_.model == NormalModel::linear && !(base_.rolling_stiffness > 0);
  }
  Vec3 wall_impulse_{};
  Vec3 wall_force_on_spheres() const;
  // Per sphere i: its pairs as the first body, pairs_[first_start_[i] .. first_start_[i + 1]),
  // and the slots of those where it is the second, [second_start_[i], second_start_[i + 1]).
  std::vector<long> first_start_, second_start_;
  // For the contact blocks: per sphere j, its slots from pairs in earlier chunks end here.
  std::vector<long> second_across_end_;
  void index_pairs();
};

}  // namespace debris::dem
