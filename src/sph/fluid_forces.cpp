// The fluid pair loop (physics/sph-dem.md sections 4.1-4.4, 5, 10.2): one gather per particle
// over the fluid neighbours, the wall markers and the bodies' markers, whose pairs' reactions it
// can sum into the bodies' loads. The options are template parameters, so the inner loops carry
// no per-pair branch on them.
#include "debris/sph/fluid_forces.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "debris/sph/fluid_terms.hpp"
#include "debris/sph/kernels.hpp"
#include "debris/sph/pair_buffer.hpp"

namespace debris::sph {
namespace {

using dem::operator+=;

struct Accumulator {
  double ax = 0, ay = 0, az = 0, continuity = 0, diffusion = 0;
  long pairs = 0;
};

constexpr long kGroup = kGroupCells;

// The terms of one particle's pairs, one entry per pair, summed afterwards.
struct PairTerms {
  std::vector<double> continuity, diffusion, ax, ay, az;
  void reserve(std::size_t n) {
    if (ax.size() >= n) return;
    for (auto* a : {&continuity, &diffusion, &ax, &ay, &az}) a->resize(n);
  }
};

// One chunk of the pair loop's groups' load on one body: the reactions of the pairs of the
// chunk's particles with the body's markers, in particle and pair order.
struct ChunkLoad {
  long chunk;
  std::uint32_t body;
  dem::Vec3 force, torque;
};

// The pair loop's chunks of groups (21 spans of body markers): a chunk is one thread's, in
// order, whatever the thread count.
constexpr long kChunkGroups = 21 * (kBodySpanCells / kGroup);

// Sum of t[0..n) in a fixed order (8 interleaved partial sums, then added in turn), the same
// for any thread count; the interleaving lets the loop vectorise.
inline double fixed_order_sum(const double* __restrict t, int n) {
  alignas(64) double lane[8] = {};
  int k = 0;
#if defined(__AVX512F__)
  // The lanes in one register, the last partial 8 added under a mask: the lanes past n add
  // +0, which leaves them as they are (a lane that starts at +0 is never -0).
  __m512d sum = _mm512_setzero_pd();
  for (; k + 8 <= n; k += 8) sum = _mm512_add_pd(sum, _mm512_loadu_pd(t + k));
  if (k < n)
    sum = _mm512_add_pd(sum,
                        _mm512_maskz_loadu_pd(static_cast<__mmask8>((1u << (n - k)) - 1), t + k));
  _mm512_store_pd(lane, sum);
#else
  for (; k + 8 <= n; k += 8) {
    for (int l = 0; l < 8; ++l) lane[l] += t[k + l];
  }
  for (int l = 0; k + l < n; ++l) lane[l] += t[k + l];
#endif
  return ((lane[0] + lane[1]) + (lane[2] + lane[3])) + ((lane[4] + lane[5]) + (lane[6] + lane[7]));
}

template <typename Kernel, bool kDiffusion, bool kLaminar>
struct FluidLoop {
  const GridGeometry& grid;
  const ParticleSet& f;
  const CellRanges& fluid_cells;
  MarkerCells walls;
  BodyMarkers bodies;
  const FluidForceParameters& p;
  Kernel kernel;
  double support2, eta2, mu_sum;

  // Fluid-fluid pairs of particle i over the packed candidates of its cell: continuity,
  // density diffusion, pressure, artificial and laminar viscosity.
  Accumulator fluid_pairs(long i, CellCandidates& c, PairTerms& t, const double* __restrict inv_rho,
                          const double* __restrict p_rho2) const {
    const double xi = f.x[i], yi = f.y[i], zi = f.z[i];
    c.select(xi, yi, zi, support2, static_cast<std::uint32_t>(i));
    const double* __restrict vx = f.vx.data();
    const double* __restrict vy = f.vy.data();
    const double* __restrict vz = f.vz.data();
    const double* __restrict density = f.density.data();
    const double* __restrict sound = f.sound_speed.data();
    const double* __restrict mass = f.mass.data();
    const std::uint32_t* __restrict hit = c.hit.data();
    const std::uint32_t* __restrict cj = c.j.data();
    const double* __restrict cx = c.x.data();
    const double* __restrict cy = c.y.data();
    const double* __restrict cz = c.z.data();
    const double* __restrict cr = c.r2.data();
    const double vxi = vx[i], vyi = vy[i], vzi = vz[i];
    const double rho_i = density[i], c_i = sound[i], inv_rho_i = inv_rho[i];
    const double p_rho2_i = p_rho2[i];
    const int count = c.hits;
    t.reserve(static_cast<std::size_t>(c.count));
    double* __restrict t_cont = t.continuity.data();
    double* __restrict t_diff = t.diffusion.data();
    double* __restrict t_ax = t.ax.data();
    double* __restrict t_ay = t.ay.data();
    double* __restrict t_az = t.az.data();
    // Each pair's terms into per-pair arrays, summed afterwards in a fixed order; the divisions
    // by r^2 + eta^2 and by rho_bar share one reciprocal. The pass is vectorised (gathers through
    // the hit index): one pair per lane, no sum across lanes, so the sums keep their fixed order.
#pragma omp simd
    for (int n = 0; n < count; ++n) {
      const std::uint32_t k = hit[n];
      const std::uint32_t j = cj[k];
      const double dx = xi - cx[k], dy = yi - cy[k], dz = zi - cz[k], r2 = cr[k];
      const double fr = kernel.gradient_factor(std::sqrt(r2));
      const double dvx = vxi - vx[j], dvy = vyi - vy[j], dvz = vzi - vz[j];
      const double v_dot_x = dvx * dx + dvy * dy + dvz * dz;
      const double rho_j = density[j], m_j = mass[j];
      const double volume_j = m_j * inv_rho[j];
      const double d2 = r2 + eta2, rho_sum = rho_i + rho_j;
      const double q = 1.0 / (d2 * rho_sum);
      const double inv_d2 = q * rho_sum, inv_rho_bar = 2.0 * q * d2;
      t_cont[n] = continuity_term(volume_j, v_dot_x, fr);
      if constexpr (kDiffusion) {
        const double g_dot_x = p.gravity[0] * dx + p.gravity[1] * dy + p.gravity[2] * dz;
        const double psi =
            rho_j - rho_i - hydrostatic_density_difference(p.hydrostatic_density, g_dot_x);
        // density_diffusion_term (fluid_terms.hpp, section 4.1) with 1/(r^2 + eta^2) = inv_d2.
        t_diff[n] = psi * volume_j * (-fr * r2) * inv_d2;
      }
      // Monaghan 1992, section 4.3
      const double pi_ij = artificial_viscosity_of_reciprocals(v_dot_x, inv_d2, inv_rho_bar, p.h,
                                                               c_i + sound[j], p.alpha, p.beta);
      const double fp = pressure_factor(m_j, p_rho2_i, p_rho2[j], pi_ij, fr);
      double fax = fp * dx, fay = fp * dy, faz = fp * dz;
      if constexpr (kLaminar) {
        // Morris et al. 1997, section 4.4, with m_j/(rho_i rho_j) = V_j / rho_i.
        const double fv =
            morris_viscosity_of_reciprocals(volume_j * inv_rho_i, mu_sum, fr, r2, inv_d2);
        fax += fv * dvx;
        fay += fv * dvy;
        faz += fv * dvz;
      }
      t_ax[n] = fax;
      t_ay[n] = fay;
      t_az[n] = faz;
    }
    const double continuity = fixed_order_sum(t_cont, count);
    const double diffusion = kDiffusion ? fixed_order_sum(t_diff, count) : 0.0;
    const double ax = fixed_order_sum(t_ax, count), ay = fixed_order_sum(t_ay, count),
                 az = fixed_order_sum(t_az, count);
    return {ax, ay, az, continuity, diffusion, count};
  }

  // What particle i needs of itself for its marker pairs.
  struct MarkerSide {
    double vx, vy, vz, density, sound_speed, pressure;
  };
  // Read through plain pointers taken once, so that the reactions' pass vectorises.
  struct FluidSide {
    const double *vx, *vy, *vz, *density, *sound_speed, *pressure;
    explicit FluidSide(const ParticleSet& f)
        : vx(f.vx.data()),
          vy(f.vy.data()),
          vz(f.vz.data()),
          density(f.density.data()),
          sound_speed(f.sound_speed.data()),
          pressure(f.pressure.data()) {}
    MarkerSide operator()(long i) const {
      return {vx[i], vy[i], vz[i], density[i], sound_speed[i], pressure[i]};
    }
  };

  struct MarkerTerm {
    double ax, ay, az, continuity;
  };
  // The marker fields a pair reads, as plain pointers taken once per set, so that the pair
  // passes vectorise (gathers through the marker index). The viscous terms' velocity: the
  // ghost velocity for no-slip walls, the wall's own for free slip.
  struct MarkerFields {
    const double *wall_vx, *wall_vy, *wall_vz, *viscous_vx, *viscous_vy, *viscous_vz;
    const double *pressure, *density, *sound_speed, *volume;
    MarkerFields(const MarkerSet& m, bool no_slip)
        : wall_vx(m.wall_vx.data()),
          wall_vy(m.wall_vy.data()),
          wall_vz(m.wall_vz.data()),
          viscous_vx(no_slip ? m.ghost_vx.data() : wall_vx),
          viscous_vy(no_slip ? m.ghost_vy.data() : wall_vy),
          viscous_vz(no_slip ? m.ghost_vz.data() : wall_vz),
          pressure(m.pressure.data()),
          density(m.density.data()),
          sound_speed(m.sound_speed.data()),
          volume(m.volume.data()) {}
  };

  // Particle i's terms from marker k at x_ik = (dx, dy, dz), r^2 = r2 (sections 5, 10.2):
  // continuity with the wall's velocity, pressure with the extrapolated p_k and rho_k, m_k =
  // rho_k V_k; viscous terms with the ghost velocity for no-slip walls, none (laminar) and the
  // wall velocity (artificial) for free slip. The one function for the particle's gather and
  // the marker's reaction, so that they cancel pair by pair.
  MarkerTerm marker_term(const MarkerFields& m, std::uint32_t k, const MarkerSide& i, double dx,
                         double dy, double dz, double r2) const {
    const double fr = kernel.gradient_factor(std::sqrt(r2));
    const double wall_dot_x =
        (i.vx - m.wall_vx[k]) * dx + (i.vy - m.wall_vy[k]) * dy + (i.vz - m.wall_vz[k]) * dz;
    MarkerTerm t{0, 0, 0, continuity_term(m.volume[k], wall_dot_x, fr)};
    const double dvx = i.vx - m.viscous_vx[k], dvy = i.vy - m.viscous_vy[k],
                 dvz = i.vz - m.viscous_vz[k];
    const double v_dot_x = dvx * dx + dvy * dy + dvz * dz;
    const double rho_i = i.density, rho_k = m.density[k], m_k = rho_k * m.volume[k];
    // One reciprocal for 1/(r^2 + eta^2), 1/rho_bar, 1/rho_i and 1/rho_k.
    const double d2 = r2 + eta2, rho_sum = rho_i + rho_k, rho_ik = rho_i * rho_k;
    const double q = 1.0 / (d2 * rho_sum * rho_ik);
    const double inv_d2 = q * rho_sum * rho_ik, inv_rho_bar = 2.0 * q * d2 * rho_ik;
    const double inv_rho_ik = q * d2 * rho_sum;
    const double inv_rho_i = inv_rho_ik * rho_k, inv_rho_k = inv_rho_ik * rho_i;
    // Monaghan 1992, section 4.3
    const double pi_ik = artificial_viscosity_of_reciprocals(
        v_dot_x, inv_d2, inv_rho_bar, p.h, i.sound_speed + m.sound_speed[k], p.alpha, p.beta);
    const double fp = pressure_factor(m_k, i.pressure * inv_rho_i * inv_rho_i,
                                      m.pressure[k] * inv_rho_k * inv_rho_k, pi_ik, fr);
    t.ax = fp * dx;
    t.ay = fp * dy;
    t.az = fp * dz;
    if constexpr (kLaminar) {
      if (p.no_slip_walls) {
        // Morris et al. 1997, section 4.4
        const double fv = morris_viscosity_of_reciprocals(m_k * inv_rho_ik, mu_sum, fr, r2, inv_d2);
        t.ax += fv * dvx;
        t.ay += fv * dvy;
        t.az += fv * dvz;
      }
    }
    return t;
  }

  // Particle i's pairs with the markers of one set, packed in c: as the fluid pairs, the terms
  // of a vectorised pass into per-pair arrays, then summed in a fixed order.
  void marker_pairs(long i, CellCandidates& c, const MarkerSet& m, PairTerms& t,
                    Accumulator& acc) const {
    if (c.count == 0) return;
    const double xi = f.x[i], yi = f.y[i], zi = f.z[i];
    c.select(xi, yi, zi, support2, ~std::uint32_t{0});
    const MarkerSide side = FluidSide(f)(i);
    const MarkerFields fields(m, p.no_slip_walls);
    const int count = c.hits;
    t.reserve(static_cast<std::size_t>(c.count));
    const std::uint32_t* __restrict hit = c.hit.data();
    const std::uint32_t* __restrict cj = c.j.data();
    const double* __restrict cx = c.x.data();
    const double* __restrict cy = c.y.data();
    const double* __restrict cz = c.z.data();
    const double* __restrict cr = c.r2.data();
    double* __restrict t_cont = t.continuity.data();
    double* __restrict t_ax = t.ax.data();
    double* __restrict t_ay = t.ay.data();
    double* __restrict t_az = t.az.data();
#pragma omp simd
    for (int n = 0; n < count; ++n) {
      const std::uint32_t h = hit[n];
      const MarkerTerm term =
          marker_term(fields, cj[h], side, xi - cx[h], yi - cy[h], zi - cz[h], cr[h]);
      t_cont[n] = term.continuity;
      t_ax[n] = term.ax;
      t_ay[n] = term.ay;
      t_az[n] = term.az;
    }
    acc.ax += fixed_order_sum(t_ax, count);
    acc.ay += fixed_order_sum(t_ay, count);
    acc.az += fixed_order_sum(t_az, count);
    acc.continuity += fixed_order_sum(t_cont, count);
    acc.pairs += count;
  }

  // f_k = -sum_i m_i a_ik for marker k over its fluid neighbours, the pairs selected in c
  // (section 10.2), in packing order.
  void marker_reaction(const MarkerSet& m, long k, const CellCandidates& c, double* force_x,
                       double* force_y, double* force_z) const {
    const double xk = m.x[k], yk = m.y[k], zk = m.z[k];
    // The pair terms of a vectorised pass, then summed in a fixed order (a scratch per thread).
    thread_local PairTerms t;
    const int count = c.hits;
    t.reserve(static_cast<std::size_t>(c.count));
    const std::uint32_t* __restrict hit = c.hit.data();
    const std::uint32_t* __restrict cj = c.j.data();
    const double* __restrict cx = c.x.data();
    const double* __restrict cy = c.y.data();
    const double* __restrict cz = c.z.data();
    const double* __restrict cr = c.r2.data();
    const double* __restrict mass = f.mass.data();
    const MarkerFields fields(m, p.no_slip_walls);
    const FluidSide fluid_side(f);
    double* __restrict t_ax = t.ax.data();
    double* __restrict t_ay = t.ay.data();
    double* __restrict t_az = t.az.data();
#pragma omp simd
    for (int n = 0; n < count; ++n) {
      const std::uint32_t h = hit[n], i = cj[h];
      const MarkerTerm term = marker_term(fields, static_cast<std::uint32_t>(k), fluid_side(i),
                                          cx[h] - xk, cy[h] - yk, cz[h] - zk, cr[h]);
      t_ax[n] = -mass[i] * term.ax;
      t_ay[n] = -mass[i] * term.ay;
      t_az[n] = -mass[i] * term.az;
    }
    force_x[k] = fixed_order_sum(t_ax, count);
    force_y[k] = fixed_order_sum(t_ay, count);
    force_z[k] = fixed_order_sum(t_az, count);
  }

  // Adds the reactions f_k = -m_i a_ik of particle i's pairs with the body markers selected in
  // c, their a_ik in t (as marker_pairs left them), to the loads of `chunk`: the entries of
  // `loads` from `first` on, one per body. Each run of pairs with one body is summed first.
  void add_body_reactions(long i, const CellCandidates& c, const PairTerms& t, long chunk,
                          std::size_t first, std::vector<ChunkLoad>& loads) const {
    if (c.count == 0) return;  // (marker_pairs selected nothing: c.hits is another's)
    const double m_i = f.mass[i];
    const std::uint32_t* __restrict hit = c.hit.data();
    const std::uint32_t* __restrict cj = c.j.data();
    const double* __restrict ax = t.ax.data();
    const double* __restrict ay = t.ay.data();
    const double* __restrict az = t.az.data();
    for (int n = 0; n < c.hits;) {
      const std::uint32_t b = bodies.body[cj[hit[n]]];
      dem::Vec3 force{}, torque{};
      for (; n < c.hits && bodies.body[cj[hit[n]]] == b; ++n) {
        const dem::Vec3 f_k{-m_i * ax[n], -m_i * ay[n], -m_i * az[n]};
        force += f_k;
        torque += dem::cross(bodies.arm[cj[hit[n]]], f_k);  // (x_k - X_c) x f_k (section 10.1)
      }
      std::size_t e = first;
      while (e < loads.size() && loads[e].body != b) ++e;
      if (e == loads.size()) loads.push_back({chunk, b, {}, {}});
      loads[e].force += force;
      loads[e].torque += torque;
    }
  }

  // The reactions of every marker of `m`, its fluid neighbours gathered as the extrapolation
  // gathers them.
  void reactions(const MarkerSet& m, const std::vector<long>& groups, double* force_x,
                 double* force_y, double* force_z) const {
    for_each_marker_with_fluid(grid, fluid_cells, f, p.fluid_bounds, m, groups, p.fluid_reach,
                               [&](long k, CellCandidates& c) {
                                 c.select(m.x[k], m.y[k], m.z[k], support2, ~std::uint32_t{0});
                                 marker_reaction(m, k, c, force_x, force_y, force_z);
                               });
  }

  // Writes each particle's rates to `out` (the set the loop reads, given writable), and with
  // `loads` the bodies' loads.
  PairCount run(ParticleSet& out, BodyLoads* loads) const {
    const long n = static_cast<long>(f.size());
    // Groups of kGroup cells along x (contiguous in the sorted set) share their candidates.
    const long nx = grid.cells[0], groups_per_row = (nx + kGroup - 1) / kGroup;
    const long groups = groups_per_row * (grid.cell_count() / nx);
    const double diffusion_scale = 2.0 * p.delta * p.h * p.sound_speed;  // 2 delta h c_0
    const double support = std::sqrt(support2);
    // Per particle, for the pair loop: 1/rho and p/rho^2 (transient, 16 B per particle).
    std::vector<double> inv_rho(static_cast<std::size_t>(n)), p_rho2(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) {
      inv_rho[i] = 1.0 / f.density[i];
      p_rho2[i] = f.pressure[i] * inv_rho[i] * inv_rho[i];
    }
    long pairs = 0, fewest = n > 0 ? std::numeric_limits<long>::max() : 0;
    const bool reduce_loads = loads != nullptr && !bodies.empty();
    std::vector<ChunkLoad> chunk_loads;  // of all threads
#pragma omp parallel reduction(+ : pairs) reduction(min : fewest)
    {
      CellCandidates fluid, wall_markers, body_markers;
      long body_span = -1;  // the first cell of the span whose body markers body_markers holds
      PairTerms terms;
      std::vector<ChunkLoad> my_loads;
      long chunk = -1;
      std::size_t chunk_first = 0;  // the entries of `chunk` in my_loads
      // One cell of the sorted set at a time: its particles share the packed candidates. Each
      // particle's sums run in packing order, whatever thread takes the cell. Chunks of 21
      // spans' worth of groups, so that a thread mostly packs a span's body markers once.
#pragma omp for schedule(dynamic, kChunkGroups)
      for (long group = 0; group < groups; ++group) {
        const long row = group / groups_per_row,
                   first = row * nx + (group % groups_per_row) * kGroup;
        const long last = std::min(first + kGroup, (row + 1) * nx);
        const long b = fluid_cells.start[first], e = fluid_cells.start[last];
        if (b == e) continue;
        std::array<double, 3> lo, hi;
        bounding_box(f.x.data(), f.y.data(), f.z.data(), b, e, lo, hi);
        fluid.pack(grid, fluid_cells, f.x.data(), f.y.data(), f.z.data(), lo, hi, p.fluid_reach);
        wall_markers.count = 0;
        if (!walls.empty() && (!walls.near || walls.near[first])) {
          const MarkerSet& m = *walls.markers;
          wall_markers.pack(grid, *walls.cells, m.x.data(), m.y.data(), m.z.data(), lo, hi,
                            support);
        }
        if (!bodies.empty()) {
          // The span of kBodySpanCells cells holding the group: its particles (contiguous in
          // the sorted set) share the body markers within the support of their box, packed once
          // whatever thread meets the span first, so the same for any thread count.
          const long span = first - (first - row * nx) % kBodySpanCells;
          if (span != body_span) {
            const long span_last = std::min(span + kBodySpanCells, (row + 1) * nx);
            std::array<double, 3> span_lo, span_hi;
            bounding_box(f.x.data(), f.y.data(), f.z.data(), fluid_cells.start[span],
                         fluid_cells.start[span_last], span_lo, span_hi);
            body_markers.pack(grid, *bodies.grids, static_cast<std::uint32_t>(span), span_lo,
                              span_hi, support);
            body_span = span;
          }
        }
        if (reduce_loads && group / kChunkGroups != chunk) {
          chunk = group / kChunkGroups;
          chunk_first = my_loads.size();
        }
        for (long i = b; i < e; ++i) {
          Accumulator acc = fluid_pairs(i, fluid, terms, inv_rho.data(), p_rho2.data());
          if (!walls.empty()) marker_pairs(i, wall_markers, *walls.markers, terms, acc);
          if (!bodies.empty()) {
            marker_pairs(i, body_markers, *bodies.markers, terms, acc);
            if (reduce_loads)
              add_body_reactions(i, body_markers, terms, chunk, chunk_first, my_loads);
          }
          out.density_rate[i] = f.density[i] * acc.continuity + diffusion_scale * acc.diffusion;
          out.ax[i] = acc.ax + p.gravity[0];
          out.ay[i] = acc.ay + p.gravity[1];
          out.az[i] = acc.az + p.gravity[2];
          pairs += acc.pairs;
          fewest = std::min(fewest, acc.pairs);
        }
      }
      if (reduce_loads) {
#pragma omp critical(debris_sph_body_loads)
        chunk_loads.insert(chunk_loads.end(), my_loads.begin(), my_loads.end());
      }
    }
    if (reduce_loads) {
      // Chunk by chunk, in order (one entry per chunk and body): the same sums for any thread
      // count (section 10.1, point 5).
      std::sort(chunk_loads.begin(), chunk_loads.end(), [](const ChunkLoad& a, const ChunkLoad& b) {
        return a.chunk != b.chunk ? a.chunk < b.chunk : a.body < b.body;
      });
      loads->force.assign(bodies.bodies, dem::Vec3{});
      loads->torque.assign(bodies.bodies, dem::Vec3{});
      for (const ChunkLoad& l : chunk_loads) {
        loads->force[l.body] += l.force;
        loads->torque[l.body] += l.torque;
      }
    }
    return {pairs, fewest};
  }
};

// The loop for the given kernel and options (template parameters, no per-pair branches on
// them); `body` runs it.
template <typename Kernel, bool kDiffusion, bool kLaminar, typename Body>
auto with_loop(const GridGeometry& grid, const ParticleSet& fluid, const CellRanges& fluid_cells,
               MarkerCells walls, BodyMarkers bodies, const FluidForceParameters& p, Body&& body) {
  // eta^2 = 0.01 h^2 (notation of physics/sph-dem.md); mu_i + mu_j = 2 mu for one fluid.
  const FluidLoop<Kernel, kDiffusion, kLaminar> loop{grid,
                                                     fluid,
                                                     fluid_cells,
                                                     walls,
                                                     bodies,
                                                     p,
                                                     Kernel(p.h),
                                                     4.0 * p.h * p.h,
                                                     0.01 * p.h * p.h,
                                                     2.0 * p.viscosity};
  return body(loop);
}

template <typename Body>
auto dispatch(const GridGeometry& grid, const ParticleSet& fluid, const CellRanges& fluid_cells,
              MarkerCells walls, BodyMarkers bodies, const FluidForceParameters& p, Body&& body) {
  const bool diffusion = p.delta > 0, laminar = p.viscosity > 0;
  const auto options = [&]<typename Kernel>() {
    if (diffusion && laminar)
      return with_loop<Kernel, true, true>(grid, fluid, fluid_cells, walls, bodies, p, body);
    if (diffusion)
      return with_loop<Kernel, true, false>(grid, fluid, fluid_cells, walls, bodies, p, body);
    if (laminar)
      return with_loop<Kernel, false, true>(grid, fluid, fluid_cells, walls, bodies, p, body);
    return with_loop<Kernel, false, false>(grid, fluid, fluid_cells, walls, bodies, p, body);
  };
  if (p.kernel == KernelType::wendland_c2) return options.template operator()<WendlandC2>();
  return options.template operator()<CubicSpline>();
}

// Sizes the per-marker forces to n zeros; false when there is no marker.
bool zero_forces(std::size_t n, std::vector<double>& force_x, std::vector<double>& force_y,
                 std::vector<double>& force_z) {
  force_x.assign(n, 0.0);
  force_y.assign(n, 0.0);
  force_z.assign(n, 0.0);
  return n > 0;
}

}  // namespace

PairCount fluid_forces(const GridGeometry& grid, ParticleSet& fluid, const CellRanges& fluid_cells,
                       MarkerCells walls, BodyMarkers bodies, const FluidForceParameters& p,
                       BodyLoads* loads) {
  return dispatch(grid, fluid, fluid_cells, walls, bodies, p,
                  [&](const auto& loop) { return loop.run(fluid, loads); });
}

void marker_reactions(const GridGeometry& grid, const ParticleSet& fluid,
                      const CellRanges& fluid_cells, const MarkerSet& markers,
                      const std::vector<long>& groups, const FluidForceParameters& p,
                      std::vector<double>& force_x, std::vector<double>& force_y,
                      std::vector<double>& force_z) {
  if (!zero_forces(markers.size(), force_x, force_y, force_z)) return;
  dispatch(grid, fluid, fluid_cells, {}, {}, p, [&](const auto& loop) {
    loop.reactions(markers, groups, force_x.data(), force_y.data(), force_z.data());
    return 0;
  });
}

std::vector<std::uint8_t> groups_near_markers(const GridGeometry& grid,
                                              const CellRanges& marker_cells, double reach) {
  // The cells holding markers, dilated axis by axis (a box is separable): a group starting at
  // cell g covers g .. g + kGroup - 1 along x, so it is near a marker cell m when, along x,
  // m lies in [g - k, g + kGroup - 1 + k], and along y and z in [g - k, g + k], with k the
  // reach in cells plus one (a bound on a cell face).
  const long cells = grid.cell_count();
  std::vector<std::uint8_t> near(static_cast<std::size_t>(cells)), dilated(near.size());
  for (long c = 0; c < cells; ++c) near[c] = marker_cells.start[c + 1] > marker_cells.start[c];
  const std::array<long, 3> n{grid.cells[0], grid.cells[1], grid.cells[2]};
  const std::array<long, 3> stride{1, n[0], n[0] * n[1]};
  for (int a = 0; a < 3; ++a) {
    const long k = static_cast<long>(std::ceil(reach / grid.cell_size[a])) + 1;
    const long above = a == 0 ? kGroup - 1 + k : k;
    for (long c = 0; c < cells; ++c) {
      const long i = c / stride[a] % n[a], base = c - i * stride[a];
      std::uint8_t any = 0;
      for (long m = i - k; m <= i + above && !any; ++m) {
        long w = m;
        if (grid.periodic[a]) {
          w = (m % n[a] + n[a]) % n[a];
        } else if (m < 0 || m >= n[a]) {
          continue;
        }
        any = near[base + w * stride[a]];
      }
      dilated[c] = any;
    }
    near.swap(dilated);
  }
  return near;
}

}  // namespace debris::sph
