#pragma once
// Neighbour candidates packed from the cell grid and selected branch-free, so that the pair
// physics runs over hits only (physics/sph-dem.md section 3).
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#ifdef __AVX2__
#include <immintrin.h>
#endif

#include "debris/sph/body_grids.hpp"
#include "debris/sph/neighbour_grid.hpp"
#include "debris/sph/particles.hpp"

namespace debris::sph {

// The candidates shared by a group of particles (one cell of the sorted set): the particles
// of the cells within `reach` of the group's bounding box, packed once with their periodic
// shift applied, so that each particle of the group selects its neighbours by a plain loop
// over contiguous arrays (physics/sph-dem.md section 3).
struct CellCandidates {
  std::vector<std::uint32_t> j;    // index in the searched set
  std::vector<double> x, y, z;     // position + periodic shift
  std::vector<double> r2;          // |x_i - x_j|^2 of the particle being selected
  std::vector<std::uint32_t> hit;  // positions in the packed arrays of the selected pairs
  int count = 0, hits = 0;

  void reserve(std::size_t n) {
    if (j.size() >= n) return;
    for (auto* a : {&x, &y, &z, &r2}) a->resize(n);
    j.resize(n);
    hit.resize(n + 8);  // the compaction stores up to eight indices past the last hit
  }

  // Packs the particles of the set at (px, py, pz) in the cells within `reach` of the box
  // [lo, hi] (support + drift since the sort: a particle moved by at most the drift is packed
  // when it lies within the support of the box).
  void pack(const GridGeometry& grid, const CellRanges& ranges, const double* px, const double* py,
            const double* pz, const std::array<double, 3>& lo, const std::array<double, 3>& hi,
            double reach) {
    count = 0;
    for_each_candidate_run_box(
        grid, ranges, lo, hi, reach,
        [&](std::uint32_t b, std::uint32_t e, double sx, double sy, double sz) {
          append(b, e, px, py, pz, {sx, sy, sz});
        });
  }

  // The same, keeping only the particles within `reach` of the box itself (each tested by its
  // distance to the box): fewer candidates where the box is smaller than the cells around it
  // and many points select from them (a group of markers). The same points in the same order
  // as pack's that lie within the reach.
  void pack_within(const GridGeometry& grid, const CellRanges& ranges, const double* px,
                   const double* py, const double* pz, const std::array<double, 3>& lo,
                   const std::array<double, 3>& hi, double reach) {
    count = 0;
    for_each_candidate_run_box(
        grid, ranges, lo, hi, reach,
        [&](std::uint32_t b, std::uint32_t e, double sx, double sy, double sz) {
          reserve(static_cast<std::size_t>(count) + (e - b) + 8);
          append_within(b, e, px, py, pz, {sx, sy, sz}, {lo[0] - sx, lo[1] - sy, lo[2] - sz},
                        {hi[0] - sx, hi[1] - sy, hi[2] - sz}, reach * reach);
        });
  }

  // Packs the body markers of `m` (and their periodic images) within `reach` of the box
  // [lo, hi] of a fluid group starting at the fluid's grid cell `first`: those of the bodies'
  // grid cells near the box, each tested by its distance to the box.
  void pack(const GridGeometry& fluid, const BodyGrids& m, std::uint32_t first,
            const std::array<double, 3>& lo, const std::array<double, 3>& hi, double reach) {
    count = 0;
    for_each_body_image_near(
        fluid, m, first, lo, hi, reach, [&](std::uint32_t body, const std::array<double, 3>& s) {
          // The box in the frame of the body's markers (their positions are x + s).
          const std::array<double, 3> body_lo{lo[0] - s[0], lo[1] - s[1], lo[2] - s[2]},
              body_hi{hi[0] - s[0], hi[1] - s[1], hi[2] - s[2]};
          const std::vector<std::uint32_t>& start = m.cells[body].start;
          reserve(static_cast<std::size_t>(count) + (start.back() - start.front()) + 8);
          for_each_body_run(m.grid[body], m.cells[body], body_lo, body_hi, reach,
                            [&](std::uint32_t b, std::uint32_t e) {
                              append_within(b, e, m.x.data(), m.y.data(), m.z.data(), s, body_lo,
                                            body_hi, reach * reach);
                            });
        });
  }

  // Selects the packed candidates j != skip within sqrt(support2) of (xi, yi, zi): r2 for all
  // of them, then their positions in `hit` (in packing order).
  void select(double xi, double yi, double zi, double support2, std::uint32_t skip) {
    const int n = count;
    const std::uint32_t* __restrict cj = j.data();
    const double* __restrict cx = x.data();
    const double* __restrict cy = y.data();
    const double* __restrict cz = z.data();
    double* __restrict rr = r2.data();
    for (int k = 0; k < n; ++k) {
      const double ddx = xi - cx[k], ddy = yi - cy[k], ddz = zi - cz[k];
      rr[k] = ddx * ddx + ddy * ddy + ddz * ddz;
    }
    std::uint32_t* __restrict h = hit.data();
    int m = 0, k = 0;
#if defined(__AVX512F__) && defined(__AVX512VL__)
    // Eight candidates at a time: the hit mask compresses their indices in a register, all
    // eight are stored, and the count advances by the hits (stream compaction).
    const __m512d limit = _mm512_set1_pd(support2);
    const __m256i self = _mm256_set1_epi32(static_cast<int>(skip));
    const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    for (; k + 8 <= n; k += 8) {
      const __mmask8 near = _mm512_cmp_pd_mask(_mm512_loadu_pd(rr + k), limit, _CMP_LT_OQ);
      const __m256i j8 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cj + k));
      const __mmask8 mask = near & ~_mm256_cmpeq_epi32_mask(j8, self);
      _mm256_storeu_si256(
          reinterpret_cast<__m256i*>(h + m),
          _mm256_maskz_compress_epi32(mask, _mm256_add_epi32(_mm256_set1_epi32(k), lanes)));
      m += __builtin_popcount(static_cast<unsigned>(mask));
    }
    if (k < n) {  // the last ones, under a mask of those left
      const __mmask8 left = static_cast<__mmask8>((1u << (n - k)) - 1);
      const __mmask8 near =
          _mm512_mask_cmp_pd_mask(left, _mm512_maskz_loadu_pd(left, rr + k), limit, _CMP_LT_OQ);
      const __m256i j8 = _mm256_maskz_loadu_epi32(left, cj + k);
      const __mmask8 mask = near & ~_mm256_cmpeq_epi32_mask(j8, self);
      _mm256_storeu_si256(
          reinterpret_cast<__m256i*>(h + m),
          _mm256_maskz_compress_epi32(mask, _mm256_add_epi32(_mm256_set1_epi32(k), lanes)));
      m += __builtin_popcount(static_cast<unsigned>(mask));
      k = n;
    }
#elif defined(__AVX2__)
    // Four candidates at a time: the hit mask picks their compacted offsets from a table and
    // all four indices are stored, the count advancing by the hits (stream compaction).
    const __m256d limit = _mm256_set1_pd(support2);
    const __m128i self = _mm_set1_epi32(static_cast<int>(skip));
    for (; k + 4 <= n; k += 4) {
      const int near =
          _mm256_movemask_pd(_mm256_cmp_pd(_mm256_loadu_pd(rr + k), limit, _CMP_LT_OQ));
      const __m128i j4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(cj + k));
      const int same = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(j4, self)));
      const int mask = near & ~same;
      const __m128i offsets =
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(kCompaction[mask].data()));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(h + m),
                       _mm_add_epi32(_mm_set1_epi32(k), offsets));
      m += __builtin_popcount(static_cast<unsigned>(mask));
    }
#endif
    for (; k < n; ++k) {
      h[m] = static_cast<std::uint32_t>(k);
      m += (rr[k] < support2) & (cj[k] != skip);
    }
    hits = m;
  }

 private:
  // Appends the points b .. e-1 of the set at (mx, my, mz) within sqrt(reach2) of the box
  // [lo, hi] (in the points' frame), shifted by `shift` (room reserved by the caller: 8 past the
  // last point appended).
  void append_within(std::uint32_t b, std::uint32_t e, const double* __restrict mx,
                     const double* __restrict my, const double* __restrict mz,
                     const std::array<double, 3>& shift, const std::array<double, 3>& lo,
                     const std::array<double, 3>& hi, double reach2) {
    std::uint32_t k = b;
#if defined(__AVX512F__) && defined(__AVX512VL__)
    // Eight at a time: the mask of those in reach compresses them to the end of the arrays.
    const __m512d lo_x = _mm512_set1_pd(lo[0]), lo_y = _mm512_set1_pd(lo[1]),
                  lo_z = _mm512_set1_pd(lo[2]), hi_x = _mm512_set1_pd(hi[0]),
                  hi_y = _mm512_set1_pd(hi[1]), hi_z = _mm512_set1_pd(hi[2]);
    const __m512d s_x = _mm512_set1_pd(shift[0]), s_y = _mm512_set1_pd(shift[1]),
                  s_z = _mm512_set1_pd(shift[2]), limit = _mm512_set1_pd(reach2),
                  zero = _mm512_setzero_pd();
    const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    // (maskz_max: GCC 12's _mm512_max_pd reads an undefined pass-through register, which
    // -Wmaybe-uninitialized reports.)
    const auto gap = [&](__m512d p, __m512d l, __m512d h) {
      const __m512d outside = _mm512_maskz_max_pd(0xFF, _mm512_sub_pd(l, p), _mm512_sub_pd(p, h));
      return _mm512_maskz_max_pd(0xFF, outside, zero);
    };
    // Eight at a time, the last ones under a mask of the points left.
    for (; k < e; k += 8) {
      const __mmask8 left = e - k >= 8 ? 0xFF : static_cast<__mmask8>((1u << (e - k)) - 1);
      const __m512d qx = _mm512_maskz_loadu_pd(left, mx + k),
                    qy = _mm512_maskz_loadu_pd(left, my + k),
                    qz = _mm512_maskz_loadu_pd(left, mz + k);
      const __m512d gx = gap(qx, lo_x, hi_x), gy = gap(qy, lo_y, hi_y), gz = gap(qz, lo_z, hi_z);
      const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(gx, gx), _mm512_mul_pd(gy, gy)),
                                       _mm512_mul_pd(gz, gz));
      const __mmask8 in = _mm512_mask_cmp_pd_mask(left, d2, limit, _CMP_LT_OQ);
      // Compressed in registers and stored whole (room reserved): a compressing store to
      // memory is microcoded and slow on AMD Zen 4.
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(j.data() + count),
                          _mm256_maskz_compress_epi32(
                              in, _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), lanes)));
      _mm512_storeu_pd(x.data() + count, _mm512_maskz_compress_pd(in, _mm512_add_pd(qx, s_x)));
      _mm512_storeu_pd(y.data() + count, _mm512_maskz_compress_pd(in, _mm512_add_pd(qy, s_y)));
      _mm512_storeu_pd(z.data() + count, _mm512_maskz_compress_pd(in, _mm512_add_pd(qz, s_z)));
      count += __builtin_popcount(static_cast<unsigned>(in));
    }
#endif
    for (; k < e; ++k) {
      const double qx = mx[k], qy = my[k], qz = mz[k];
      const double gx = std::max({lo[0] - qx, qx - hi[0], 0.0});
      const double gy = std::max({lo[1] - qy, qy - hi[1], 0.0});
      const double gz = std::max({lo[2] - qz, qz - hi[2], 0.0});
      j[count] = k;
      x[count] = qx + shift[0];
      y[count] = qy + shift[1];
      z[count] = qz + shift[2];
      count += (gx * gx + gy * gy) + gz * gz < reach2;
    }
  }

  // Appends the points b .. e-1 of the set at (px, py, pz), shifted by `shift`.
  void append(std::uint32_t b, std::uint32_t e, const double* px, const double* py,
              const double* pz, const std::array<double, 3>& shift) {
    reserve(static_cast<std::size_t>(count) + (e - b));
    std::uint32_t* __restrict cj = j.data() + count;
    double* __restrict cx = x.data() + count;
    double* __restrict cy = y.data() + count;
    double* __restrict cz = z.data() + count;
    const std::uint32_t n = e - b;
    for (std::uint32_t k = 0; k < n; ++k) {
      cj[k] = b + k;
      cx[k] = px[b + k] + shift[0];
      cy[k] = py[b + k] + shift[1];
      cz[k] = pz[b + k] + shift[2];
    }
    count += static_cast<int>(n);
  }

#if defined(__AVX2__) && !(defined(__AVX512F__) && defined(__AVX512VL__))
  // For each 4-bit hit mask, the positions of its set bits, packed to the front.
  static constexpr auto kCompaction = [] {
    std::array<std::array<std::int32_t, 4>, 16> t{};
    for (int mask = 0; mask < 16; ++mask) {
      int m = 0;
      for (int b = 0; b < 4; ++b) {
        if (mask & (1 << b)) t[mask][m++] = b;
      }
    }
    return t;
  }();
#endif
};

// The neighbours of one particle, by the same pack and select as the solver's grouped loops
// (a group of one): index and x_ij of every pair with r < 2h. For single queries and tests.
struct PairBuffer {
  std::vector<std::uint32_t> j;
  std::vector<double> dx, dy, dz, r2;
  int count = 0;

  // Collects the particles j != skip of the set at (x, y, z) (structure of arrays) within
  // sqrt(support2) of (xi, yi, zi), searching cells within `reach` (support + drift since the
  // sort), with x_ij = x_i - (x_j + periodic shift).
  void gather(const GridGeometry& grid, const CellRanges& ranges, const double* x, const double* y,
              const double* z, double xi, double yi, double zi, double reach, double support2,
              std::uint32_t skip) {
    candidates_.pack(grid, ranges, x, y, z, {xi, yi, zi}, {xi, yi, zi}, reach);
    candidates_.select(xi, yi, zi, support2, skip);
    count = candidates_.hits;
    // Room for every candidate, as the packed arrays have.
    const auto room = static_cast<std::size_t>(candidates_.count);
    if (j.size() < room) {
      for (auto* v : {&dx, &dy, &dz, &r2}) v->resize(room);
      j.resize(room);
    }
    for (int n = 0; n < count; ++n) {
      const std::uint32_t k = candidates_.hit[n];
      j[n] = candidates_.j[k];
      dx[n] = xi - candidates_.x[k];
      dy[n] = yi - candidates_.y[k];
      dz[n] = zi - candidates_.z[k];
      r2[n] = candidates_.r2[k];
    }
  }

 private:
  CellCandidates candidates_;
};

// The bounding box [lo, hi] of the points b .. e-1 (e > b).
inline void bounding_box(const double* x, const double* y, const double* z, long b, long e,
                         std::array<double, 3>& lo, std::array<double, 3>& hi) {
  lo = {x[b], y[b], z[b]};
  hi = lo;
  for (long k = b + 1; k < e; ++k) {
    lo = {std::min(lo[0], x[k]), std::min(lo[1], y[k]), std::min(lo[2], z[k])};
    hi = {std::max(hi[0], x[k]), std::max(hi[1], y[k]), std::max(hi[2], z[k])};
  }
}

// Groups of a point set (markers) sorted by cell that share packed candidates: the points in 3
// consecutive cells along x. Returns the first point of each group, then the set's size.
inline std::vector<long> cell_groups(const GridGeometry& grid,
                                     const std::vector<std::uint32_t>& cell) {
  constexpr std::uint32_t kGroup = 3;
  const std::uint32_t nx = static_cast<std::uint32_t>(grid.cells[0]);
  const auto group_of = [&](std::uint32_t c) { return c / nx * nx + c % nx / kGroup; };
  const long n = static_cast<long>(cell.size());
  std::vector<long> first;
  for (long k = 0; k < n; ++k) {
    if (k == 0 || group_of(cell[k]) != group_of(cell[k - 1])) first.push_back(k);
  }
  first.push_back(n);
  return first;
}

// The box [lo, hi] holding the points (x, y, z) of a set of n > 0, computed in parallel.
inline void bounding_box_parallel(const double* x, const double* y, const double* z, long n,
                                  std::array<double, 3>& lo, std::array<double, 3>& hi) {
  double x0 = x[0], y0 = y[0], z0 = z[0], x1 = x0, y1 = y0, z1 = z0;
#pragma omp parallel for schedule(static) reduction(min : x0, y0, z0) reduction(max : x1, y1, z1)
  for (long k = 0; k < n; ++k) {
    x0 = std::min(x0, x[k]);
    y0 = std::min(y0, y[k]);
    z0 = std::min(z0, z[k]);
    x1 = std::max(x1, x[k]);
    y1 = std::max(y1, y[k]);
    z1 = std::max(z1, z[k]);
  }
  lo = {x0, y0, z0};
  hi = {x1, y1, z1};
}

// The bounding box of the particles of `f`, computed in parallel; for an empty set, a box that
// holds nothing (lo > hi).
inline Bounds bounds_of(const ParticleSet& f) {
  Bounds b = Bounds::none();
  if (f.size() > 0) {
    bounding_box_parallel(f.x.data(), f.y.data(), f.z.data(), static_cast<long>(f.size()), b.lo,
                          b.hi);
  }
  return b;
}

// Calls visit(k, candidates) for every marker k of the set `m`, in parallel over its groups
// (`first`: the first marker of each group of nearby markers, then m.size(); cell_groups for a
// cell-sorted set): each group packs once the fluid within `reach` of its bounding box, and its
// markers select their neighbours from that (extrapolation, reactions). A group farther than
// `reach` from the fluid's bounding box `fluid_bounds` (bounds_of(f), computed once per
// evaluation) along a closed axis has no fluid neighbour: its markers are visited with no
// candidates, without the search of its cells.
template <typename Visit>
void for_each_marker_with_fluid(const GridGeometry& grid, const CellRanges& fluid_cells,
                                const ParticleSet& f, const Bounds& fluid_bounds,
                                const MarkerSet& m, const std::vector<long>& first, double reach,
                                Visit&& visit) {
  const long groups = static_cast<long>(first.size()) - 1;
  const auto beyond_reach = [&](const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
    if (f.size() == 0) return true;
    for (int a = 0; a < 3; ++a) {
      if (!grid.periodic[a] &&
          (lo[a] - reach > fluid_bounds.hi[a] || hi[a] + reach < fluid_bounds.lo[a]))
        return true;
    }
    return false;
  };
#pragma omp parallel
  {
    CellCandidates c;
#pragma omp for schedule(dynamic, 16)
    for (long group = 0; group < groups; ++group) {
      const long b = first[group], e = first[group + 1];
      std::array<double, 3> lo, hi;
      bounding_box(m.x.data(), m.y.data(), m.z.data(), b, e, lo, hi);
      if (beyond_reach(lo, hi)) {
        c.count = 0;
      } else {
        c.pack_within(grid, fluid_cells, f.x.data(), f.y.data(), f.z.data(), lo, hi, reach);
      }
      for (long k = b; k < e; ++k) visit(k, c);
    }
  }
}

}  // namespace debris::sph
