#pragma once
// The markers of moving bodies indexed for the fluid loop's searches (physics/sph-dem.md
// sections 3, 10.2): each body's markers in the cells of a small grid of its own, aligned with
// the fluid's, of cells of about the support, just covering the body; and a coarse grid
// listing the bodies near each of its cells. A span of fluid cells (kBodySpanCells along x)
// searches the bodies listed at its first cell, each in its own grid, instead of a table over
// every cell of the fluid's grid, which the few bodies barely occupy.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "debris/sph/neighbour_grid.hpp"

namespace debris::sph {

// The squared distance from the box `b` shifted by `shift` to the box [lo, hi].
inline double squared_gap(const Bounds& b, const std::array<double, 3>& shift,
                          const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double s = b.lo[a] + shift[a], t = b.hi[a] + shift[a];
    const double g = t < lo[a] ? lo[a] - t : s > hi[a] ? s - hi[a] : 0.0;
    d2 += g * g;
  }
  return d2;
}

struct BodyGrids {
  // Cells of the fluid's grid per coarse cell along each axis.
  static constexpr int kCoarse = 4;

  // Per marker, in sorted order: its position about its body's centre wrapped into the fluid's
  // grid, so that a body's markers stay together where it crosses a periodic face (its images
  // are found by shifting the whole body).
  std::vector<double> x, y, z;
  // Per body: the bounds of its markers, the ball about the bounds' centre that holds them
  // (centre, radius), its grid (closed on every axis) and the markers in each cell of it
  // (indices into the sorted markers).
  std::vector<Bounds> bounds;
  std::vector<std::array<double, 4>> ball;
  std::vector<GridGeometry> grid;
  std::vector<CellRanges> cells;
  // Per coarse cell, the bodies an image of which comes within the reach of a box that a fluid
  // group starting in the coarse cell may have: [coarse_first[c], [c + 1]) in coarse_body.
  std::array<int, 3> coarse_cells{};
  std::vector<std::uint32_t> coarse_first, coarse_body;
  // The markers' groups for the passes over them (for_each_marker_with_fluid): the first
  // marker of each nonempty cell of the bodies' grids, then the markers' count.
  std::vector<long> groups;

  // Sorts the markers at (px, py, pz) (positions as for x, y, z) of the bodies `body` by body,
  // and by cell of the body's grid within it (stable), and indexes them for searches within
  // `reach` from groups of cells of `fluid` spanning `group_cells` cells along x from their
  // first, holding particles at most a cell from their cells. Returns the permutation: sorted
  // marker k is marker order[k].
  std::vector<std::uint32_t> sort(const GridGeometry& fluid, const std::vector<std::uint32_t>& body,
                                  const std::vector<double>& px, const std::vector<double>& py,
                                  const std::vector<double>& pz, std::size_t bodies, double reach,
                                  int group_cells);
  std::size_t bytes() const;
};

// Calls visit(body, shift) for every body listed at the coarse cell of the fluid's grid cell
// `first` and each periodic image of it (shift added to its markers' positions) whose bounds
// and ball come within `reach` of the box [lo, hi].
template <typename Visit>
void for_each_body_image_near(const GridGeometry& fluid, const BodyGrids& m, std::uint32_t first,
                              const std::array<double, 3>& lo, const std::array<double, 3>& hi,
                              double reach, Visit&& visit) {
  const std::uint32_t nx = static_cast<std::uint32_t>(fluid.cells[0]),
                      ny = static_cast<std::uint32_t>(fluid.cells[1]), k = BodyGrids::kCoarse;
  const std::uint32_t cx = static_cast<std::uint32_t>(m.coarse_cells[0]),
                      cy = static_cast<std::uint32_t>(m.coarse_cells[1]);
  const std::uint32_t coarse =
      (first / (nx * ny) / k * cy + first / nx % ny / k) * cx + first % nx / k;
  const double reach2 = reach * reach;
  for (std::uint32_t n = m.coarse_first[coarse]; n < m.coarse_first[coarse + 1]; ++n) {
    const std::uint32_t b = m.coarse_body[n];
    const Bounds& box = m.bounds[b];
    const std::array<double, 4>& ball = m.ball[b];
    const Bounds centre{{ball[0], ball[1], ball[2]}, {ball[0], ball[1], ball[2]}};
    const double within = ball[3] + reach;
    // Per axis, the images (0, then -period and +period along a periodic axis) within reach.
    std::array<std::array<double, 3>, 3> shifts{};
    std::array<int, 3> images{};
    for (int a = 0; a < 3; ++a) {
      const double period = fluid.upper[a] - fluid.lower[a];
      for (const double s : {0.0, -period, period}) {
        if (s != 0.0 && !fluid.periodic[a]) break;
        if (box.hi[a] + s < lo[a] - reach || box.lo[a] + s > hi[a] + reach) continue;
        shifts[a][images[a]++] = s;
      }
    }
    for (int i = 0; i < images[0]; ++i) {
      for (int j = 0; j < images[1]; ++j) {
        for (int l = 0; l < images[2]; ++l) {
          const std::array<double, 3> shift{shifts[0][i], shifts[1][j], shifts[2][l]};
          if (squared_gap(box, shift, lo, hi) < reach2 &&
              squared_gap(centre, shift, lo, hi) < within * within)
            visit(b, shift);
        }
      }
    }
  }
}

// Calls visit(begin, end) for the runs of markers of one body grid `g` (its ranges `r`) in
// the cells within `reach` of the box [lo, hi], one run per row of cells (y, z): the rows the
// box widened by `reach` covers, each narrowed along x to what its distance across leaves of
// the reach. The grid's edge cells reach to infinity (they hold what rounding clamps into them).
template <typename Visit>
void for_each_body_run(const GridGeometry& g, const CellRanges& r, const std::array<double, 3>& lo,
                       const std::array<double, 3>& hi, double reach, Visit&& visit) {
  const auto first_cell = [&](int a, double at) {
    return std::max(0, static_cast<int>(std::floor((at - g.lower[a]) / g.cell_size[a])));
  };
  const auto last_cell = [&](int a, double at) {
    return std::min(g.cells[a] - 1,
                    static_cast<int>(std::floor((at - g.lower[a]) / g.cell_size[a])));
  };
  // The distance from the box to cell k along axis a.
  const auto gap = [&](int a, int k) {
    const double s = k == 0 ? -1e300 : g.lower[a] + k * g.cell_size[a];
    const double t = k == g.cells[a] - 1 ? 1e300 : g.lower[a] + (k + 1) * g.cell_size[a];
    return hi[a] < s ? s - hi[a] : lo[a] > t ? lo[a] - t : 0.0;
  };
  const double reach2 = reach * reach;
  const int z0 = first_cell(2, lo[2] - reach), z1 = last_cell(2, hi[2] + reach);
  const int y0 = first_cell(1, lo[1] - reach), y1 = last_cell(1, hi[1] + reach);
  for (int kz = z0; kz <= z1; ++kz) {
    const double dz = gap(2, kz);
    for (int ky = y0; ky <= y1; ++ky) {
      const double dy = gap(1, ky), rest = reach2 - dy * dy - dz * dz;
      if (rest < 0) continue;
      const double across = std::sqrt(rest);
      const int x0 = first_cell(0, lo[0] - across), x1 = last_cell(0, hi[0] + across);
      if (x0 > x1) continue;
      const std::size_t row = (static_cast<std::size_t>(kz) * g.cells[1] + ky) * g.cells[0];
      const std::uint32_t begin = r.start[row + x0], end = r.start[row + x1 + 1];
      if (begin < end) visit(begin, end);
    }
  }
}

}  // namespace debris::sph
