// The DEM system (physics/sph-dem.md sections 9.1-9.4).
#include "debris/dem/system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "debris/dem/contact_block.hpp"
#include "debris/dem/contact_geometry.hpp"

namespace debris::dem {
namespace {

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("DEM: " + what); }

bool finite_positive(double v) { return v > 0 && std::isfinite(v); }

}  // namespace

DemSystem::DemSystem(const DemConfig& config, SphereSet spheres, Walls walls)
    : config_(config), spheres_(std::move(spheres)), walls_(std::move(walls)) {
  if (config_.model == NormalModel::linear &&
      !(config_.normal_stiffness >= 0 && std::isfinite(config_.normal_stiffness)))
    invalid("normal_stiffness must be finite and >= 0 (0: from impact_speed)");
  if (!finite_positive(config_.impact_speed)) invalid("impact_speed must be finite and > 0");
  if (config_.model == NormalModel::hertz) {
    if (!finite_positive(config_.young_modulus)) invalid("young_modulus must be finite and > 0");
    if (!(config_.poisson_ratio >= 0 && config_.poisson_ratio < 0.5))
      invalid("poisson_ratio must be in [0, 0.5)");
  }
  if (!(config_.restitution > 0 && config_.restitution <= 1))
    invalid("restitution must be in (0, 1]");
  if (!(config_.friction >= 0)) invalid("friction must be >= 0");
  if (!(config_.normal_damping_rate >= 0) || !(config_.tangential_damping_rate >= 0))
    invalid("damping rates must be >= 0");
  // Each wall's own mu, where it has one, in wall_forces' order.
  const auto own_friction = [&](const std::optional<double>& mu, const std::string& wall) {
    if (mu && !(*mu >= 0 && std::isfinite(*mu)))
      invalid(wall + ": friction must be finite and >= 0, got " + std::to_string(*mu));
    wall_friction_.push_back(mu);
  };
  for (std::size_t k = 0; k < walls_.planes.size(); ++k)
    own_friction(walls_.planes[k].friction, "plane wall " + std::to_string(k));
  for (std::size_t k = 0; k < walls_.triangles.size(); ++k)
    own_friction(walls_.triangles[k].friction, "triangle wall " + std::to_string(k));
  for (std::size_t k = 0; k < walls_.segments.size(); ++k)
    own_friction(walls_.segments[k].friction, "segment wall " + std::to_string(k));
  for (PlaneWall& w : walls_.planes) {
    const double n = norm(w.normal);
    if (!(n > 0)) invalid("a plane wall needs a non-zero normal");
    w.normal = (1.0 / n) * w.normal;
  }
  for (const TriangleWall& t : walls_.triangles) {
    if (!(t.halo >= 0) || !(norm(cross(t.b - t.a, t.c - t.a)) > 0))
      invalid("a triangle wall needs three distinct, non-collinear corners and a halo >= 0");
    std::array<Vec3, 2> box{t.a, t.a};
    for (const Vec3& v : {t.b, t.c}) {
      for (int a = 0; a < 3; ++a) {
        box[0][a] = std::min(box[0][a], v[a]);
        box[1][a] = std::max(box[1][a], v[a]);
      }
    }
    for (int a = 0; a < 3; ++a) {
      box[0][a] -= t.halo;
      box[1][a] += t.halo;
    }
    triangle_box_.push_back(box);
  }
  for (const SegmentWall& w : walls_.segments) {
    if (!(w.halo > 0)) invalid("a segment wall needs a halo > 0");
  }
  double m_min = std::numeric_limits<double>::infinity();
  double r_min = std::numeric_limits<double>::infinity(), r_max = 0;
  for (std::size_t i = 0; i < spheres_.size(); ++i) {
    m_min = std::min(m_min, spheres_.mass[i]);
    r_min = std::min(r_min, spheres_.radius[i]);
    r_max = std::max(r_max, spheres_.radius[i]);
  }
  if (config_.model == NormalModel::linear && config_.normal_stiffness == 0 &&
      spheres_.size() > 0) {
    // K_n = m_e (v_imp / (0.01 R*))^2 for two of the lightest, smallest spheres (section 9.2)
    const double m_e = 0.5 * m_min, r_e = 0.5 * r_min, v = config_.impact_speed / (0.01 * r_e);
    config_.normal_stiffness = m_e * v * v;
  }
  skin_ = config_.skin > 0 ? config_.skin : 0.2 * r_min;  // a tenth of the smallest diameter
  for (int a = 0; a < 3; ++a) {
    if (!config_.periodic[a]) continue;
    // The minimum image needs a period of more than twice the pair-list reach (one sphere has
    // no pairs, but must not meet its own image).
    const double period = config_.box_upper[a] - config_.box_lower[a];
    if (spheres_.size() > 1 && !(period > 2 * (2 * r_max + skin_)))
      invalid("a periodic axis must be longer than two sphere diameters plus the skin");
    if (spheres_.size() == 1 && !(period > 2 * r_max + skin_))
      invalid("a periodic axis must be longer than the sphere's diameter plus the skin");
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
  if (config_.model == NormalModel::hertz) {
    const double e = config_.young_modulus, nu = config_.poisson_ratio;
    base_ = hertz_constants(e, nu, e, nu, 1.0, 1.0, config_.restitution, config_.friction);
    base_.rolling_ratio = config_.rolling_ratio;
    base_.rolling_friction = config_.rolling_friction;
  } else {
    base_.normal_stiffness = config_.normal_stiffness;  // equal K_n: 2 K K / (K + K) = K
    base_.tangential_stiffness = config_.tangential_ratio * config_.normal_stiffness;
    base_.friction = config_.friction;
    base_.rolling_stiffness = config_.rolling_ratio * base_.tangential_stiffness;
    base_.rolling_friction = config_.rolling_friction;
    restitution_factor_ = normal_damping_from_restitution(1.0, 1.0, config_.restitution);
  }
  for (Vec3& x : spheres_.position) wrap(x);
  build_pairs();
  compute_loads(0.0);
}

void DemSystem::wrap(Vec3& x) const {
  for (int a = 0; a < 3; ++a) {
    if (!config_.periodic[a]) continue;
    const double lo = config_.box_lower[a], length = config_.box_upper[a] - lo;
    x[a] -= length * std::floor((x[a] - lo) / length);
    if (x[a] >= lo + length) x[a] = lo;  // round-off at the upper face
  }
}

Vec3 DemSystem::separation(const Vec3& a, const Vec3& b) const {
  // Both inside the box along a periodic axis (wrap), so |d| < L: one image shift at most.
  Vec3 d = a - b;
  for (int k = 0; k < 3; ++k) {
    if (!config_.periodic[k]) continue;
    const double length = config_.box_upper[k] - config_.box_lower[k];
    if (d[k] > 0.5 * length) {
      d[k] -= length;
    } else if (d[k] < -0.5 * length) {
      d[k] += length;
    }
  }
  return d;
}

inline PairConstants DemSystem::constants(std::uint32_t i, std::uint32_t j) const {
  const double m_i = spheres_.mass[i];
  const bool wall = j >= spheres_.size();
  // m_e = m_1 m_2 / (m_1 + m_2); against a fixed wall or sphere the free body's mass (9.1)
  const double m_e = wall || spheres_.fixed[j] ? m_i
                     : spheres_.fixed[i]       ? spheres_.mass[j]
                                               : m_i * spheres_.mass[j] / (m_i + spheres_.mass[j]);
  // R* = R_1 R_2 / (R_1 + R_2); a wall is flat (R = inf): R* = R (section 9.2)
  const double r_e =
      wall ? spheres_.radius[i]
           : spheres_.radius[i] * spheres_.radius[j] / (spheres_.radius[i] + spheres_.radius[j]);
  PairConstants c = base_;
  c.effective_mass = m_e;
  c.effective_radius = r_e;
  // mu = max(mu_1, mu_2) or the wall's mu (section 9.2)
  if (wall && wall_friction_[j - spheres_.size()])
    c.friction = *wall_friction_[j - spheres_.size()];
  if (c.model == NormalModel::linear) {
    // G_n = 2 |ln e| sqrt(K_n m_e) / sqrt(pi^2 + ln^2 e), or m_e gamma_n (section 9.2)
    c.normal_damping = config_.normal_damping_rate > 0
                           ? m_e * config_.normal_damping_rate
                           : restitution_factor_ * std::sqrt(c.normal_stiffness * m_e);
    c.tangential_damping = m_e * config_.tangential_damping_rate;
  }
  return c;
}

std::optional<ContactGeometry> DemSystem::sphere_pair(const Pair& pair) const {
  // The partner's image next to sphere i.
  const Vec3& xi = spheres_.position[pair.i];
  const Vec3 xj = xi - separation(xi, spheres_.position[pair.j]);
  return sphere_sphere(xi, spheres_.radius[pair.i], xj, spheres_.radius[pair.j]);
}

std::optional<ContactGeometry> DemSystem::geometry(const Pair& pair) const {
  const std::size_t n = spheres_.size();
  const Vec3& xi = spheres_.position[pair.i];
  if (pair.j >= n) {
    const double r = spheres_.radius[pair.i];
    std::size_t k = pair.j - n;
    if (k < walls_.planes.size()) {
      const PlaneWall& w = walls_.planes[k];
      return sphere_plane(xi, r, w.point, w.normal);
    }
    k -= walls_.planes.size();
    if (k < walls_.triangles.size()) {
      const TriangleWall& t = walls_.triangles[k];
      bool on_face = false;
      return sphere_feature(xi, r, closest_point_on_triangle(xi, t.a, t.b, t.c, on_face), t.halo);
    }
    const SegmentWall& w = walls_.segments[k - walls_.triangles.size()];
    return sphere_feature(xi, r, closest_point_on_segment(xi, w.a, w.b), w.halo);
  }
  return sphere_pair(pair);
}

void DemSystem::build_pairs() {
  // Cells of at least the largest contact distance plus the skin, over the bounding box (the
  // period along periodic axes); spheres sorted by cell (counting sort); each sphere meets
  // the later spheres of its 27 cells within r_i + r_j + skin, in parallel. O(N).
  const std::size_t n = spheres_.size();
  std::vector<Pair> pairs;
  if (n > 0) {
    double r_max = 0;
    Vec3 lo = spheres_.position[0], hi = lo;
    for (std::size_t i = 0; i < n; ++i) {
      r_max = std::max(r_max, spheres_.radius[i]);
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], spheres_.position[i][a]);
        hi[a] = std::max(hi[a], spheres_.position[i][a]);
      }
    }
    const double reach = 2 * r_max + skin_;
    std::array<long, 3> dims{};
    Vec3 size{};
    double grow = 1;
    for (;;) {  // at most ~8 cells per sphere, however far the spheres spread
      for (int a = 0; a < 3; ++a) {
        if (config_.periodic[a]) {
          lo[a] = config_.box_lower[a];
          const double length = config_.box_upper[a] - lo[a];
          dims[a] = std::max(1L, static_cast<long>(length / (grow * reach)));
          size[a] = length / dims[a];
        } else {
          size[a] = grow * reach;
          dims[a] = static_cast<long>((hi[a] - lo[a]) / size[a]) + 1;
        }
      }
      if (static_cast<double>(dims[0]) * dims[1] * dims[2] <= 8.0 * n + 27) break;
      grow *= 2;
    }
    const auto cell_of = [&](const Vec3& x, int a) {
      return std::clamp(static_cast<long>((x[a] - lo[a]) / size[a]), 0L, dims[a] - 1);
    };
    const long cells = dims[0] * dims[1] * dims[2];
    std::vector<long> start(cells + 1, 0), order(n), own(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& x = spheres_.position[i];
      own[i] = (cell_of(x, 2) * dims[1] + cell_of(x, 1)) * dims[0] + cell_of(x, 0);
      ++start[own[i] + 1];
    }
    for (long c = 0; c < cells; ++c) start[c + 1] += start[c];
    std::vector<long> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[own[i]]++] = static_cast<long>(i);
    // In parallel over the spheres, each thread a contiguous range of them (what they find
    // in order, each sphere's pairs sorted): the threads' lists, one after the other, are the
    // pairs sorted by (i, j), the same for any thread count.
    const auto by_second = [](const Pair& a, const Pair& b) { return a.j < b.j; };
    std::vector<std::vector<Pair>> found(static_cast<std::size_t>(omp_get_max_threads()));
#pragma omp parallel if (n > 1024)
    {
      const auto threads = static_cast<std::size_t>(omp_get_num_threads()),
                 thread = static_cast<std::size_t>(omp_get_thread_num());
      const std::size_t first = n * thread / threads, last = n * (thread + 1) / threads;
      std::vector<Pair>& mine = found[thread];
      for (std::size_t i = first; i < last; ++i) {
        const std::size_t begin = mine.size();
        const Vec3& x = spheres_.position[i];
        // The distinct neighbour cells along each axis (wrapped where periodic).
        std::array<std::array<long, 3>, 3> axis{};
        std::array<int, 3> count{};
        for (int a = 0; a < 3; ++a) {
          const long c = cell_of(x, a);
          for (long d = -1; d <= 1; ++d) {
            long k = c + d;
            if (config_.periodic[a]) {
              k = (k % dims[a] + dims[a]) % dims[a];
            } else if (k < 0 || k >= dims[a]) {
              continue;
            }
            if (std::find(axis[a].begin(), axis[a].begin() + count[a], k) ==
                axis[a].begin() + count[a]) {
              axis[a][count[a]++] = k;
            }
          }
        }
        for (int zc = 0; zc < count[2]; ++zc) {
          for (int yc = 0; yc < count[1]; ++yc) {
            for (int xc = 0; xc < count[0]; ++xc) {
              const long c = (axis[2][zc] * dims[1] + axis[1][yc]) * dims[0] + axis[0][xc];
              for (long k = start[c]; k < start[c + 1]; ++k) {
                const auto j = static_cast<std::size_t>(order[k]);
                if (j <= i || (spheres_.fixed[i] && spheres_.fixed[j])) continue;
                const double limit = spheres_.radius[i] + spheres_.radius[j] + skin_;
                const Vec3 d = separation(x, spheres_.position[j]);
                if (dot(d, d) < limit * limit) {
                  mine.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
                }
              }
            }
          }
        }
        if (!spheres_.fixed[i]) {
          // Walls within the sphere's radius, their halo and the skin.
          const double r = spheres_.radius[i];
          std::uint32_t wall = static_cast<std::uint32_t>(n);
          for (const PlaneWall& w : walls_.planes) {
            if (dot(x - w.point, w.normal) < r + skin_)
              mine.push_back({static_cast<std::uint32_t>(i), wall});
            ++wall;
          }
          for (std::size_t k = 0; k < walls_.triangles.size(); ++k, ++wall) {
            const TriangleWall& t = walls_.triangles[k];
            const double reach = r + t.halo + skin_;
            bool near = true;
            for (int a = 0; a < 3; ++a)
              near = near && x[a] + reach > triangle_box_[k][0][a] - t.halo &&
                     x[a] - reach < triangle_box_[k][1][a] + t.halo;
            if (!near) continue;
            bool on_face = false;
            const Vec3 d = x - closest_point_on_triangle(x, t.a, t.b, t.c, on_face);
            if (dot(d, d) < reach * reach) mine.push_back({static_cast<std::uint32_t>(i), wall});
          }
          for (const SegmentWall& w : walls_.segments) {
            const Vec3 d = x - closest_point_on_segment(x, w.a, w.b);
            const double reach = r + w.halo + skin_;
            if (dot(d, d) < reach * reach) mine.push_back({static_cast<std::uint32_t>(i), wall});
            ++wall;
          }
        }
        // (i, j) order: the spheres' j, then the walls' (n and above).
        std::sort(mine.begin() + static_cast<long>(begin), mine.end(), by_second);
      }
    }
    std::size_t total = 0;
    for (const std::vector<Pair>& f : found) total += f.size();
    pairs.reserve(total);
    for (const std::vector<Pair>& f : found) pairs.insert(pairs.end(), f.begin(), f.end());
  }
  const auto before = [](const Pair& a, const Pair& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  };
  // Carry the histories of the pairs that stay (both lists sorted: one merge pass).
  ContactHistories history;
  history.assign(pairs.size());
  std::vector<unsigned char> touching(pairs.size(), 0);
  for (std::size_t p = 0, q = 0; p < pairs.size() && q < pairs_.size();) {
    if (before(pairs_[q], pairs[p])) {
      ++q;
    } else if (before(pairs[p], pairs_[q])) {
      ++p;
    } else {
      history.set(p, history_.get(q));
      touching[p] = touching_[q];
      ++p;
      ++q;
    }
  }
  pairs_ = std::move(pairs);
  history_ = std::move(history);
  touching_ = std::move(touching);
  loads_.assign(pairs_.size(), {});
  index_pairs();
  built_at_ = spheres_.position;
  ++builds_;
}

void DemSystem::index_pairs() {
  const std::size_t n = spheres_.size();
  first_start_.assign(n + 1, 0);
  second_start_.assign(n + 1, 0);
  for (const Pair& p : pairs_) {
    ++first_start_[p.i + 1];
    if (p.j < n) ++second_start_[p.j + 1];
  }
  for (std::size_t i = 0; i < n; ++i) {
    first_start_[i + 1] += first_start_[i];
    second_start_[i + 1] += second_start_[i];
  }
  // Slots: each sphere's second-body pairs in pair order, then the wall pairs in pair order.
  slot_pairs_.assign(pairs_.size(), 0);
  std::vector<long> fill(second_start_.begin(), second_start_.end() - 1);
  long wall_slot = second_start_[n];
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const std::uint32_t j = pairs_[p].j;
    slot_pairs_[j < n ? fill[j]++ : wall_slot++] = static_cast<std::uint32_t>(p);
  }
  if (in_blocks()) {
    // Per sphere, the end of its slots from pairs of earlier chunks (slots in pair order: those
    // come first).
    const long chunk = chunk_size(static_cast<long>(n));
    second_across_end_.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      long s = second_start_[j];
      while (s < second_start_[j + 1] &&
             static_cast<long>(pairs_[slot_pairs_[s]].i) / chunk < static_cast<long>(j) / chunk)
        ++s;
      second_across_end_[j] = s;
    }
    // the pairs' dampings, as constants() gives them
    pair_normal_damping_.resize(pairs_.size());
    pair_tangential_damping_.resize(pairs_.size());
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      const PairConstants c = constants(pairs_[p].i, pairs_[p].j);
      pair_normal_damping_[p] = c.normal_damping;
      pair_tangential_damping_[p] = c.tangential_damping;
    }
  }
}

void DemSystem::suppress_duplicate_triangle_contacts() {
  const long n = static_cast<long>(spheres_.size());
  const std::size_t first = static_cast<std::size_t>(n) + walls_.planes.size();
  const std::size_t last = first + walls_.triangles.size();
  suppressed_.assign(pairs_.size(), 0);
  // Per sphere, per surface (section 9.1's feature contacts): every face contact counts. An
  // edge or vertex contact, deepest first, counts where its point stands out of the tangent
  // plane of every contact kept before it towards the sphere, by more than a quarter of the
  // halo: a crest the sphere meets beside the face it rests on. One that does not (the border
  // of that face, a neighbour's edge in its plane, the same feature shared by several
  // triangles) is the same contact again.
#pragma omp parallel for schedule(static) if (n > 1024)
  for (long i = 0; i < n; ++i) {
    struct Touch {
      long pair;
      std::uint32_t surface;
      Vec3 point, normal;  // the closest point, and the unit normal from it to the centre
      double distance, halo;
      bool on_face;
    };
    std::vector<Touch> touches;
    const Vec3& x = spheres_.position[i];
    for (long p = first_start_[i]; p < first_start_[i + 1]; ++p) {  // walls are second bodies
      const std::size_t j = pairs_[p].j;
      if (j < first || j >= last) continue;
      const TriangleWall& t = walls_.triangles[j - first];
      bool on_face = false;
      const Vec3 point = closest_point_on_triangle(x, t.a, t.b, t.c, on_face);
      // The contact test of pair_load's geometry, so that both count the same contacts.
      if (const auto g = sphere_feature(x, spheres_.radius[i], point, t.halo))
        touches.push_back({p, t.surface, point, g->normal, norm(x - point), t.halo, on_face});
    }
    // Faces first, then edges and vertices by depth (ties: pair order).
    std::sort(touches.begin(), touches.end(), [](const Touch& a, const Touch& b) {
      if (a.on_face != b.on_face) return a.on_face;
      if (a.distance != b.distance) return a.distance < b.distance;
      return a.pair < b.pair;
    });
    for (std::size_t a = 0; a < touches.size(); ++a) {
      if (touches[a].on_face) continue;
      const double stands_out = std::max(0.25 * touches[a].halo, 1e-9 * spheres_.radius[i]);
      for (std::size_t r = 0; r < a; ++r) {
        if (suppressed_[touches[r].pair] || touches[r].surface != touches[a].surface) continue;
        if (dot(touches[a].point - touches[r].point, touches[r].normal) <= stands_out) {
          suppressed_[touches[a].pair] = 1;
          break;
        }
      }
    }
    // A contact that passes from one triangle to the next (a sphere rolling across a shared
    // edge) keeps its springs: each new contact takes the history of the nearest one of the
    // surface that ends this step, within R/2 (the contact law projects it onto the new
    // tangent plane). Section 9.1 keys the history by feature: here the features of one surface
    // hand it on.
    std::vector<long> ended;
    for (long p = first_start_[i]; p < first_start_[i + 1]; ++p) {
      const std::size_t j = pairs_[p].j;
      if (j < first || j >= last || !touching_[p]) continue;
      const bool kept = std::any_of(touches.begin(), touches.end(),
                                    [&](const Touch& t) { return t.pair == p && !suppressed_[p]; });
      if (!kept) ended.push_back(p);
    }
    for (const Touch& t : touches) {
      if (ended.empty()) break;
      if (suppressed_[t.pair] || touching_[t.pair]) continue;
      long from = -1;
      double nearest = 0.5 * spheres_.radius[i];
      for (const long q : ended) {
        const TriangleWall& w = walls_.triangles[pairs_[q].j - first];
        if (w.surface != t.surface) continue;
        bool on_face = false;
        const double d = norm(closest_point_on_triangle(x, w.a, w.b, w.c, on_face) - t.point);
        if (d <= nearest) {
          nearest = d;
          from = q;
        }
      }
      if (from < 0) continue;
      history_.set(t.pair, history_.get(from));
      ended.erase(std::find(ended.begin(), ended.end(), from));
    }
  }
}

// Sphere i's loads before its contacts: gravity and the held external loads.
void DemSystem::start_loads(long i, Vec3& force, Vec3& torque) const {
  force = spheres_.mass[i] * config_.gravity;
  torque = {};
  if (!external_force_.empty()) {
    force += external_force_[i];
    torque += external_torque_[i];
  }
}

// Sphere i's summed loads as its first-body share (a fixed sphere's too: the integration
// leaves it in place, and contact_forces reads them).
void DemSystem::store_loads(long i, const Vec3& force, const Vec3& torque) {
  spheres_.force[i] = force;
  spheres_.torque[i] = torque;
}

// Pair p's contact through contact_force, sphere i = pairs_[p].i moving as b1: its history and
// the second body's load updated, nullopt when the bodies do not touch (a contact that has
// ended forgets its history).
std::optional<ContactResult> DemSystem::pair_load(long p, const BodyMotion& b1, double dt,
                                                  bool any_suppressed) {
  const Pair& pair = pairs_[p];
  // Two spheres (most candidates) through the inlined sphere_pair, walls through geometry.
  const bool wall = pair.j >= spheres_.size();
  const auto g = !wall                              ? sphere_pair(pair)
                 : any_suppressed && suppressed_[p] ? std::nullopt
                                                    : geometry(pair);
  if (!g) {
    if (touching_[p]) {
      history_.set(p, {});
      touching_[p] = 0;
      loads_[p] = {};
    }
    return std::nullopt;
  }
  const BodyMotion b2 =
      wall ? BodyMotion{}
           : BodyMotion{spheres_.velocity[pair.j], spheres_.angular_velocity[pair.j]};
  ContactHistory h = history_.get(p);
  const ContactResult r = contact_force(constants(pair.i, pair.j), *g, b1, b2, dt, h);
  history_.set(p, h);
  loads_[p] = {-r.force, r.torque_2};
  touching_[p] = 1;
  return r;
}

// The loads of each sphere as the first body of its pairs, one sphere at a time through
// contact_force (any model).
void DemSystem::compute_first_body_loads(double dt) {
  const long n = static_cast<long>(spheres_.size());
  const bool any_suppressed = !walls_.triangles.empty();
  // Each sphere computes its pairs as the first body in pair order (their loads and histories
  // are their own: no race), sums its share and stores the second body's. The schedule is
  // static, as in the integration (bodies.cpp): each thread keeps the same spheres in its cache
  // through the step. Chunks given to whichever thread was free (dynamic, 256) balanced the
  // pairs better (the settled chute's first half of the spheres has 77.4k pairs as the first
  // body, its second half 85.1k), but moved the spheres' cache lines between the cores at every
  // loop: the kick and drift ran no faster on 2 threads than on 1.
#pragma omp parallel for schedule(static) if (n > 1024)
  for (long i = 0; i < n; ++i) {
    Vec3 force, torque;
    start_loads(i, force, torque);
    const BodyMotion b1{spheres_.velocity[i], spheres_.angular_velocity[i]};
    for (long p = first_start_[i]; p < first_start_[i + 1]; ++p) {
      const auto r = pair_load(p, b1, dt, any_suppressed);
      if (!r) continue;
      force += r->force;
      torque += r->torque_1;
    }
    store_loads(i, force, torque);
  }
}

// The same loads for a linear model without rolling resistance: the sphere pairs through
// linear_sphere_contacts, a block of pairs per call, and the wall pairs through pair_load. The
// spheres are cut into chunks of a size that depends on their number only (chunk_size). Within
// a chunk each pair's loads go straight to both spheres, in pair order, as LAMMPS' half
// neighbour lists add them; a pair whose second sphere lies in a later chunk stores that
// sphere's share, which it adds after the pairs of every chunk are done, in slot order (pair
// order). So each sphere sums its start loads, its chunk's pairs and then the earlier chunks'
// pairs in the same order on any thread count; and the second bodies' loads, 48 bytes a pair,
// are written and read back only for the pairs across chunks.
void DemSystem::compute_first_body_loads_in_blocks(double dt) {
  const long n = static_cast<long>(spheres_.size());
  if (n == 0) return;
  const bool any_suppressed = !walls_.triangles.empty();
  pack_contact_spheres(spheres_, contact_spheres_);
  ContactBlockInput in{};
  in.spheres_state = contact_spheres_.data();
  in.spheres = static_cast<std::uint32_t>(n);
  static_assert(sizeof(Pair) == 2 * sizeof(std::uint32_t));
  in.pairs = pairs_.empty() ? nullptr : &pairs_.front().i;  // read only where there are pairs
  in.normal_damping = pair_normal_damping_.data();
  in.tangential_damping = pair_tangential_damping_.data();
  in.tangential_x = history_.tangential[0].data();
  in.tangential_y = history_.tangential[1].data();
  in.tangential_z = history_.tangential[2].data();
  in.normal_stiffness = base_.normal_stiffness;
  in.tangential_stiffness = base_.tangential_stiffness;
  in.friction = base_.friction;
  for (int a = 0; a < 3; ++a)
    in.period[a] = config_.periodic[a] ? config_.box_upper[a] - config_.box_lower[a] : 0.0;
  const long chunk = chunk_size(n), chunks = (n + chunk - 1) / chunk;
#pragma omp parallel if (n > 1024)
  {
    // This thread's chunks, and their spheres.
    const int threads = omp_get_num_threads(), thread = omp_get_thread_num();
    const long begin = std::min(n, chunks * thread / threads * chunk);
    const long end = std::min(n, chunks * (thread + 1) / threads * chunk);
    // The arrays through local pointers: a store to touching_, a char, could change any member.
    const Pair* pairs = pairs_.data();
    SecondLoad* loads = loads_.data();
    unsigned char* touching = touching_.data();
    Vec3* sphere_force = spheres_.force.data();
    Vec3* sphere_torque = spheres_.torque.data();
    for (long i = begin; i < end; ++i) start_loads(i, sphere_force[i], sphere_torque[i]);
    // The sphere being summed, kept in registers while its pairs (consecutive) come, from what
    // the earlier spheres of its chunk gave it; stored when the next sphere's first pair does.
    long sphere = begin, chunk_end = begin + chunk;  // and the end of its chunk
    Vec3 force{}, torque{};
    if (begin < end) {
      force = sphere_force[begin];
      torque = sphere_torque[begin];
    }
    const auto next_sphere = [&] {
      sphere_force[sphere] = force;
      sphere_torque[sphere] = torque;
      if (++sphere < end) {
        force = sphere_force[sphere];
        torque = sphere_torque[sphere];
      }
      if (sphere == chunk_end) chunk_end += chunk;
    };
    ContactBlockOutput out;
    const long last = first_start_[end];
    for (long first = first_start_[begin]; first < last; first += kContactBlock) {
      const int count = static_cast<int>(std::min<long>(kContactBlock, last - first));
      linear_sphere_contacts(in, first, count, dt, out);
      for (int k = 0; k < count; ++k) {
        const long p = first + k;
        const long i = pairs[p].i, j = pairs[p].j;
        while (sphere < i) next_sphere();
        if (j >= n) {
          const auto r = pair_load(p, {spheres_.velocity[i], spheres_.angular_velocity[i]}, dt,
                                   any_suppressed);
          if (r) {
            force += r->force;
            torque += r->torque_1;
          }
          continue;
        }
        // Without branches on touching (a third of the pairs do not touch, in no predictable
        // order): an untouching pair's outputs are zeros, which add nothing.
        touching[p] = static_cast<unsigned char>(out.touching[k]);
        const Vec3 f{out.fx[k], out.fy[k], out.fz[k]}, t2{out.t2x[k], out.t2y[k], out.t2z[k]};
        force += f;
        torque += Vec3{out.t1x[k], out.t1y[k], out.t1z[k]};
        if (j < chunk_end) {
          sphere_force[j] -= f;
          sphere_torque[j] += t2;
        } else {
          loads[p] = {-f, t2};
        }
      }
    }
    while (sphere < end) next_sphere();
#pragma omp barrier
    // Then what the spheres receive from the pairs of earlier chunks.
    for (long j = begin; j < end; ++j)
      add_second_body_loads(j, second_across_end_[j], sphere_force[j], sphere_torque[j]);
  }
}

void DemSystem::compute_loads(double dt) {
  const long n = static_cast<long>(spheres_.size());
  if (!walls_.triangles.empty()) suppress_duplicate_triangle_contacts();
  if (in_blocks()) {
    compute_first_body_loads_in_blocks(dt);
  } else {
    compute_first_body_loads(dt);
  }
  // Then each sphere adds what it receives as the second body, in pair order (the same sums
  // on any thread count). The blocks have done it.
  if (in_blocks()) return;
#pragma omp parallel for schedule(static) if (n > 1024)
  for (long j = 0; j < n; ++j)
    add_second_body_loads(j, second_start_[j + 1], spheres_.force[j], spheres_.torque[j]);
}

void DemSystem::add_second_body_loads(long j, long end, Vec3& force, Vec3& torque) const {
  // The loads are read in no order the hardware foresees: each is fetched a few slots ahead.
  constexpr long kAhead = 16;
  const long slots = second_start_.back();
  for (long k = second_start_[j]; k < end; ++k) {
    if (k + kAhead < slots) __builtin_prefetch(&loads_[slot_pairs_[k + kAhead]]);
    const SecondLoad& load = loads_[slot_pairs_[k]];
    force += load.force;
    torque += load.torque;
  }
}

Vec3 DemSystem::wall_force_on_spheres() const {
  Vec3 f{};
  for (const Vec3& on_wall : wall_forces()) f -= on_wall;  // only free spheres meet walls
  return f;
}

void DemSystem::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) invalid("time step must be finite and > 0");
  if (config_.record_wall_impulse) wall_impulse_ += (0.5 * dt) * wall_force_on_spheres();
  first_half_step(spheres_, dt);
  const long n = static_cast<long>(spheres_.size());
  double moved2 = 0;
#pragma omp parallel for schedule(static) reduction(max : moved2) if (n > 1024)
  for (long i = 0; i < n; ++i) {
    wrap(spheres_.position[i]);
    const Vec3 d = separation(spheres_.position[i], built_at_[i]);
    moved2 = std::max(moved2, dot(d, d));
  }
  // Rebuild once a sphere has moved half the skin since the last build: two spheres then
  // approached by less than the skin, so no pair left out can touch (Verlet lists).
  if (4 * moved2 > skin_ * skin_) build_pairs();
  compute_loads(dt);
  if (config_.record_wall_impulse) wall_impulse_ += (0.5 * dt) * wall_force_on_spheres();
  second_half_step(spheres_, dt);
  time_ += dt;
}

namespace {

// Calls f(name, array) for every per-sphere array.
template <typename Set, typename F>
void for_each_sphere_array(Set& s, F&& f) {
  f("position", s.position);
  f("velocity", s.velocity);
  f("angular_velocity", s.angular_velocity);
  f("force", s.force);
  f("torque", s.torque);
  f("orientation", s.orientation);
  f("radius", s.radius);
  f("mass", s.mass);
  f("inertia", s.inertia);
  f("fixed", s.fixed);
}

}  // namespace

void DemSystem::save_state(io::CheckpointWriter& out) const {
  for_each_sphere_array(spheres_, [&](const char* name, const auto& a) {
    out.put(std::string("dem/spheres/") + name, a);
  });
  out.put("dem/pairs", pairs_);
  std::vector<ContactHistory> history(history_.size());  // one record per pair
  for (std::size_t p = 0; p < history.size(); ++p) history[p] = history_.get(p);
  out.put("dem/history", history);
  out.put("dem/touching", touching_);
  std::vector<SecondLoad> by_slot(loads_.size());  // -F and T_2 per slot (as before)
  for (std::size_t k = 0; k < by_slot.size(); ++k) by_slot[k] = loads_[slot_pairs_[k]];
  out.put("dem/second_loads", by_slot);
  out.put("dem/suppressed", suppressed_);
  out.put("dem/external_force", external_force_);
  out.put("dem/external_torque", external_torque_);
  out.put("dem/wall_impulse", wall_impulse_);
  out.put("dem/time", time_);
  out.put("dem/built_at", built_at_);
  out.put("dem/builds", builds_);
}

void DemSystem::load_state(const io::CheckpointReader& in) {
  const std::size_t n = spheres_.size();
  for_each_sphere_array(spheres_, [&](const char* name, auto& a) {
    in.get(std::string("dem/spheres/") + name, a);
    if (a.size() != n)
      throw std::runtime_error("checkpoint: " + std::to_string(a.size()) + " boulders (" + name +
                               "), this scenario has " + std::to_string(n));
  });
  in.get("dem/pairs", pairs_);
  std::vector<ContactHistory> history;
  in.get("dem/history", history);
  history_.assign(history.size());
  for (std::size_t p = 0; p < history.size(); ++p) history_.set(p, history[p]);
  in.get("dem/touching", touching_);
  std::vector<SecondLoad> by_slot;
  in.get("dem/second_loads", by_slot);
  in.get("dem/suppressed", suppressed_);
  in.get("dem/external_force", external_force_);
  in.get("dem/external_torque", external_torque_);
  in.get("dem/wall_impulse", wall_impulse_);
  in.get("dem/time", time_);
  in.get("dem/built_at", built_at_);
  in.get("dem/builds", builds_);
  const std::size_t pairs = pairs_.size();
  if (history_.size() != pairs || touching_.size() != pairs || by_slot.size() != pairs ||
      suppressed_.size() > pairs)
    throw std::runtime_error("checkpoint: DEM pair arrays of different lengths (" +
                             std::to_string(pairs) + " pairs)");
  index_pairs();
  loads_.resize(pairs);
  for (std::size_t k = 0; k < pairs; ++k) loads_[slot_pairs_[k]] = by_slot[k];
}

void DemSystem::hold(std::size_t i) {
  spheres_.fixed.at(i) = 1;
  spheres_.velocity[i] = Vec3{};
  spheres_.angular_velocity[i] = Vec3{};
  index_pairs();  // its pairs' m_e, and so the block path's dampings, change with it
}

void DemSystem::set_external_loads(const std::vector<Vec3>& force,
                                   const std::vector<Vec3>& torque) {
  if (force.size() != spheres_.size() || torque.size() != spheres_.size())
    invalid("external loads: one force and one torque per sphere");
  if (external_force_.empty()) {
    external_force_.assign(spheres_.size(), Vec3{});
    external_torque_.assign(spheres_.size(), Vec3{});
  }
  for (std::size_t i = 0; i < spheres_.size(); ++i) {
    // The held loads change: so do the current ones (a fixed sphere's too, which only
    // contact_forces reads).
    spheres_.force[i] += force[i] - external_force_[i];
    spheres_.torque[i] += torque[i] - external_torque_[i];
    external_force_[i] = force[i];
    external_torque_[i] = torque[i];
  }
}

std::vector<Vec3> DemSystem::contact_forces() const {
  const std::size_t n = spheres_.size();
  std::vector<Vec3> f(n, Vec3{});
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 force, torque;
    start_loads(static_cast<long>(i), force, torque);
    f[i] = spheres_.force[i] - force;  // the loads less gravity and the external loads
  }
  return f;
}

std::vector<Vec3> DemSystem::wall_forces() const {
  std::vector<Vec3> f(wall_count(), Vec3{});
  const std::size_t n = spheres_.size();
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    if (pairs_[p].j >= n) f[pairs_[p].j - n] += loads_[p].force;  // the wall's -F
  }
  return f;
}

long DemSystem::contact_count() const {
  long c = 0;
  for (unsigned char t : touching_) c += t;
  return c;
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
  // 1/2 K_n delta^2 (Hertz: (8/15) Y* sqrt(R*) delta^(5/2)), 1/2 K_t xi^2 (Hertz: |f|^2 /
  // (2 S_t)), 1/2 K_r xi_r^2, over the current contacts in pair order.
  double e = 0;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    if (!touching_[p]) continue;
    const auto g = geometry(pairs_[p]);
    if (!g) continue;
    const PairConstants c = constants(pairs_[p].i, pairs_[p].j);
    const ContactHistory h = history_.get(p);
    if (c.model == NormalModel::hertz) {
      const double root = std::sqrt(c.effective_radius * g->overlap);
      e += 8.0 / 15.0 * c.effective_young * root * g->overlap * g->overlap;
      const double s_t = 8 * c.effective_shear * root, k_r = c.rolling_ratio * s_t;
      if (s_t > 0) e += 0.5 * dot(h.tangential, h.tangential) / s_t;
      if (k_r > 0) e += 0.5 * dot(h.rolling, h.rolling) / k_r;  // f_r^2 / (2 K_r)
    } else {
      e += 0.5 * c.normal_stiffness * g->overlap * g->overlap +
           0.5 * c.tangential_stiffness * dot(h.tangential, h.tangential) +
           0.5 * c.rolling_stiffness * dot(h.rolling, h.rolling);
    }
  }
  return e;
}

}  // namespace debris::dem
