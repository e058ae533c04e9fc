#pragma once
// Cell-linked neighbour search (physics/sph-dem.md section 3): a box cut into cells, particles
// sorted by cell with x fastest, so that the candidates of a particle are runs of consecutive
// cells along x (contiguous memory), one run per (y, z) row of cells near it; no stored
// neighbour lists; O(N) time and memory (counting sort). The solver uses cells of half the
// kernel support (the 125-cell option of section 3, trimmed to the sphere), which halves the
// candidates of 2h cells. Periodic axes wrap by images.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace debris::sph {

// An axis-aligned box [lo, hi] holding a set of points.
struct Bounds {
  std::array<double, 3> lo{}, hi{};
  // The box of no point (lo > hi), which extending by a point makes that point's; the box of
  // all of space.
  static Bounds none() { return {{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}}; }
  static Bounds all() { return {{-1e300, -1e300, -1e300}, {1e300, 1e300, 1e300}}; }
};

struct GridGeometry {
  std::array<double, 3> lower{}, upper{};
  std::array<bool, 3> periodic{};
  std::array<int, 3> cells{};         // cells per axis
  std::array<double, 3> cell_size{};  // (upper - lower) / cells

  // Cells of at least `min_cell` over [lower, upper]; `max_reach` is the largest search radius
  // that will be asked for (support + the drift allowed between sorts). Throws
  // std::invalid_argument for an empty box, too many cells, or a periodic axis so short that a
  // search would meet a cell twice.
  static GridGeometry make(std::array<double, 3> lower, std::array<double, 3> upper,
                           std::array<bool, 3> periodic, double min_cell, double max_reach);

  long cell_count() const { return static_cast<long>(cells[0]) * cells[1] * cells[2]; }
  // The cell holding (x, y, z); coordinates outside a non-periodic range are clamped to the
  // edge cells (such particles are removed at the end of the step).
  std::uint32_t cell_of(double x, double y, double z) const;
  // Wraps a coordinate into [lower, upper) along a periodic axis.
  double wrap(int axis, double v) const;
};

// Where each cell's particles sit in a set sorted by cell: cell c holds [start[c], start[c+1]).
struct CellRanges {
  std::vector<std::uint32_t> start;
};

// Counting sort by cell: writes `cell` (the key of each particle, in the new order), `ranges`,
// and returns the permutation (new index k = old index order[k]); stable, so equal cells keep
// their relative order and the result does not depend on the thread count.
std::vector<std::uint32_t> sort_by_cell(const GridGeometry& g, const std::vector<double>& x,
                                        const std::vector<double>& y, const std::vector<double>& z,
                                        std::vector<std::uint32_t>& cell, CellRanges& ranges);

namespace detail {
// Distance from v to the slab [a, b] along one axis.
inline double slab_distance(double v, double a, double b) {
  return v < a ? a - v : v > b ? v - b : 0.0;
}
}  // namespace detail

// Calls visit(begin, end, shift_x, shift_y, shift_z) for every contiguous run of particles in
// cells that come within `reach` of the box [lo, hi] (a set with `ranges`, binned when it was
// sorted); the shift is added to a candidate's position (periodic images), so
// x_ij = x_i - (x_j + shift). A particle that moved by at most d since the sort is found when
// it lies within reach - d of the box. Rows of cells out of reach are skipped and each row is
// trimmed to the cells the reach touches, so the candidates hug the box.
template <typename Visit>
inline void for_each_candidate_run_box(const GridGeometry& g, const CellRanges& ranges,
                                       const std::array<double, 3>& lo,
                                       const std::array<double, 3>& hi, double reach,
                                       Visit&& visit) {
  const int nx = g.cells[0], ny = g.cells[1], nz = g.cells[2];
  const double cx = g.cell_size[0], cy = g.cell_size[1], cz = g.cell_size[2];
  const double lx = g.upper[0] - g.lower[0], ly = g.upper[1] - g.lower[1],
               lz = g.upper[2] - g.lower[2];
  const double reach2 = reach * reach;
  const double ax = lo[0] - g.lower[0], ay = lo[1] - g.lower[1], az = lo[2] - g.lower[2];
  const double bx = hi[0] - g.lower[0], by = hi[1] - g.lower[1], bz = hi[2] - g.lower[2];
  // Distance from the interval [a, b] to the slab [s, t] along one axis.
  const auto gap = [](double a, double b, double s, double t) {
    return b < s ? s - b : a > t ? a - t : 0.0;
  };
  // Along a closed axis the edge cells also hold the particles clamped in from outside: they
  // reach to infinity, and every index range is clamped into the grid.
  const auto distance = [&](double a, double b, int k, int n, double c, bool periodic) {
    const double s = !periodic && k == 0 ? -1e300 : k * c;
    const double t = !periodic && k == n - 1 ? 1e300 : (k + 1) * c;
    return gap(a, b, s, t);
  };
  // The cells [k0, k1] that [a - r, b + r] meets (cells of size 1 / inv_c). A product by the
  // reciprocal may move a bound by one cell where a - r or b + r falls on a cell face, where
  // that cell's points are at the reach or beyond it: never a pair (r < support < reach).
  const auto range = [](double a, double b, double r, double inv_c, int n, bool periodic, int& k0,
                        int& k1) {
    k0 = static_cast<int>(std::floor((a - r) * inv_c));
    k1 = static_cast<int>(std::floor((b + r) * inv_c));
    if (!periodic) {
      k0 = k0 < 0 ? 0 : k0 > n - 1 ? n - 1 : k0;
      k1 = k1 < 0 ? 0 : k1 > n - 1 ? n - 1 : k1;
    }
  };
  int z0, z1, y0, y1;
  const double inv_x = 1.0 / cx, inv_y = 1.0 / cy, inv_z = 1.0 / cz;
  range(az, bz, reach, inv_z, nz, g.periodic[2], z0, z1);
  range(ay, by, reach, inv_y, ny, g.periodic[1], y0, y1);
  for (int kz = z0; kz <= z1; ++kz) {
    // Periodic: indices beyond the grid are images, shifted by one period.
    const int wz = kz < 0 ? kz + nz : kz >= nz ? kz - nz : kz;
    const double sz = kz < 0 ? -lz : kz >= nz ? lz : 0.0;
    const double dz = distance(az, bz, kz, nz, cz, g.periodic[2]);
    for (int ky = y0; ky <= y1; ++ky) {
      const int wy = ky < 0 ? ky + ny : ky >= ny ? ky - ny : ky;
      const double sy = ky < 0 ? -ly : ky >= ny ? ly : 0.0;
      const double dy = distance(ay, by, ky, ny, cy, g.periodic[1]);
      const double rest = reach2 - dy * dy - dz * dz;
      if (rest < 0) continue;
      int x0, x1;
      range(ax, bx, std::sqrt(rest), inv_x, nx, g.periodic[0], x0, x1);
      const std::uint32_t row = (static_cast<std::uint32_t>(wz) * ny + wy) * nx;
      if (!g.periodic[0]) {
        visit(ranges.start[row + x0], ranges.start[row + x1 + 1], 0.0, sy, sz);
        continue;
      }
      // Periodic x: the part below 0 and the part beyond nx - 1 are images.
      if (x0 < 0) {
        visit(ranges.start[row + x0 + nx], ranges.start[row + nx], -lx, sy, sz);
        x0 = 0;
      }
      if (x1 >= nx) {
        visit(ranges.start[row], ranges.start[row + x1 - nx + 1], lx, sy, sz);
        x1 = nx - 1;
      }
      if (x0 <= x1) visit(ranges.start[row + x0], ranges.start[row + x1 + 1], 0.0, sy, sz);
    }
  }
}

// The same for the point (xi, yi, zi): the cells within `reach` of one particle.
template <typename Visit>
inline void for_each_candidate_run(const GridGeometry& g, const CellRanges& ranges, double xi,
                                   double yi, double zi, double reach, Visit&& visit) {
  const std::array<double, 3> p = {xi, yi, zi};
  for_each_candidate_run_box(g, ranges, p, p, reach, visit);
}

}  // namespace debris::sph
