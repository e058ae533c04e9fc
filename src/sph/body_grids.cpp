// Markers of moving bodies indexed for the fluid loop's searches (physics/sph-dem.md
// sections 3, 10.2).
#include "debris/sph/body_grids.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace debris::sph {
namespace {

void extend(Bounds& b, double px, double py, double pz) {
  b.lo = {std::min(b.lo[0], px), std::min(b.lo[1], py), std::min(b.lo[2], pz)};
  b.hi = {std::max(b.hi[0], px), std::max(b.hi[1], py), std::max(b.hi[2], pz)};
}

// Cells of the fluid's grid per cell of a body's grid along each axis: the fluid's cells are
// half the support; a body's grid takes cells of about the support, fewer rows to visit.
constexpr int kBodyCell = 2;

// The cells of kBodyCell^3 of the fluid's that the bounds `b` span: a grid aligned with the
// fluid's, closed.
GridGeometry covering_grid(const GridGeometry& fluid, const Bounds& b) {
  GridGeometry g;
  for (int a = 0; a < 3; ++a) {
    g.cell_size[a] = kBodyCell * fluid.cell_size[a];
    const double first = std::floor((b.lo[a] - fluid.lower[a]) / g.cell_size[a]);
    const double last = std::floor((b.hi[a] - fluid.lower[a]) / g.cell_size[a]);
    g.cells[a] = static_cast<int>(last - first) + 1;
    g.lower[a] = fluid.lower[a] + first * g.cell_size[a];
    g.upper[a] = g.lower[a] + g.cells[a] * g.cell_size[a];
  }
  return g;
}

}  // namespace

std::vector<std::uint32_t> BodyGrids::sort(const GridGeometry& fluid,
                                           const std::vector<std::uint32_t>& body,
                                           const std::vector<double>& px,
                                           const std::vector<double>& py,
                                           const std::vector<double>& pz, std::size_t bodies,
                                           double reach, int group_cells) {
  const std::size_t n = body.size();
  bounds.assign(bodies, Bounds::none());
  std::vector<std::uint32_t> first(bodies + 1, 0);  // each body's first sorted marker
  for (std::size_t k = 0; k < n; ++k) {
    extend(bounds[body[k]], px[k], py[k], pz[k]);
    ++first[body[k] + 1];
  }
  for (std::size_t b = 0; b < bodies; ++b) first[b + 1] += first[b];
  ball.assign(bodies, {0, 0, 0, 0});
  for (std::size_t b = 0; b < bodies; ++b) {
    for (int a = 0; a < 3; ++a) ball[b][a] = 0.5 * (bounds[b].lo[a] + bounds[b].hi[a]);
  }
  // The largest squared distance from each ball's centre, then its root.
  for (std::size_t k = 0; k < n; ++k) {
    std::array<double, 4>& c = ball[body[k]];
    const double dx = px[k] - c[0], dy = py[k] - c[1], dz = pz[k] - c[2];
    c[3] = std::max(c[3], dx * dx + dy * dy + dz * dz);
  }
  for (std::array<double, 4>& c : ball) c[3] = std::sqrt(c[3]);
  grid.resize(bodies);
  cells.resize(bodies);
  for (std::size_t b = 0; b < bodies; ++b) {
    grid[b] = first[b] == first[b + 1] ? GridGeometry{{}, {1, 1, 1}, {}, {1, 1, 1}, {1, 1, 1}}
                                       : covering_grid(fluid, bounds[b]);
    cells[b].start.assign(static_cast<std::size_t>(grid[b].cell_count()) + 1, 0);
  }
  // Counting sort by (body, cell of its grid), stable.
  std::vector<std::uint32_t> key(n);
  const long markers = static_cast<long>(n);
#pragma omp parallel for schedule(static)
  for (long k = 0; k < markers; ++k) {
    const GridGeometry& g = grid[body[k]];
    std::array<long, 3> i{};
    const double p[3] = {px[k], py[k], pz[k]};
    for (int a = 0; a < 3; ++a) {
      i[a] = std::clamp(static_cast<long>(std::floor((p[a] - g.lower[a]) / g.cell_size[a])), 0L,
                        static_cast<long>(g.cells[a] - 1));
    }
    key[k] = static_cast<std::uint32_t>((i[2] * g.cells[1] + i[1]) * g.cells[0] + i[0]);
  }
  for (std::size_t k = 0; k < n; ++k) ++cells[body[k]].start[key[k] + 1];
  for (std::size_t b = 0; b < bodies; ++b) {
    std::vector<std::uint32_t>& start = cells[b].start;
    start[0] = first[b];
    for (std::size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
  }
  std::vector<std::vector<std::uint32_t>> next(bodies);
  for (std::size_t b = 0; b < bodies; ++b) next[b] = cells[b].start;
  std::vector<std::uint32_t> order(n);
  for (std::size_t k = 0; k < n; ++k)
    order[next[body[k]][key[k]]++] = static_cast<std::uint32_t>(k);
  groups.clear();
  for (std::size_t b = 0; b < bodies; ++b) {
    const std::vector<std::uint32_t>& start = cells[b].start;
    for (std::size_t c = 0; c + 1 < start.size(); ++c) {
      if (start[c] < start[c + 1]) groups.push_back(start[c]);
    }
  }
  groups.push_back(static_cast<long>(n));
  x.resize(n);
  y.resize(n);
  z.resize(n);
#pragma omp parallel for schedule(static)
  for (long k = 0; k < markers; ++k) {
    x[k] = px[order[k]];
    y[k] = py[order[k]];
    z[k] = pz[order[k]];
  }

  // The coarse cells near each body's images: a group starting in coarse cell C has its box
  // within C's cells widened by one cell below and above (the drift of its particles from
  // their cells, at most a cell) and by group_cells - 1 more above along x (its own extent),
  // so a body is listed at C where an image of its bounds comes within `reach` of that
  // widened box: C from the body's lower bound less the upper widening to its upper bound
  // plus the lower one.
  std::array<double, 3> coarse_size{}, below{}, above{};
  for (int a = 0; a < 3; ++a) {
    coarse_cells[a] = (fluid.cells[a] + kCoarse - 1) / kCoarse;
    coarse_size[a] = kCoarse * fluid.cell_size[a];
    below[a] = fluid.cell_size[a] + reach;
    above[a] = (a == 0 ? group_cells : 1) * fluid.cell_size[a] + reach;
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> listed;  // (coarse cell, body)
  for (std::uint32_t b = 0; b < bodies; ++b) {
    const Bounds& box = bounds[b];
    if (first[b] == first[b + 1]) continue;  // no markers
    std::array<std::vector<double>, 3> shifts;
    for (int a = 0; a < 3; ++a) {
      const double period = fluid.upper[a] - fluid.lower[a];
      shifts[a] =
          fluid.periodic[a] ? std::vector<double>{0.0, -period, period} : std::vector<double>{0.0};
    }
    for (double sx : shifts[0]) {
      for (double sy : shifts[1]) {
        for (double sz : shifts[2]) {
          const std::array<double, 3> s{sx, sy, sz};
          std::array<std::array<int, 2>, 3> range{};
          bool inside = true;
          for (int a = 0; a < 3 && inside; ++a) {
            const double lo = box.lo[a] + s[a] - above[a] - fluid.lower[a];
            const double hi = box.hi[a] + s[a] + below[a] - fluid.lower[a];
            const int k0 = static_cast<int>(std::floor(lo / coarse_size[a]));
            const int k1 = static_cast<int>(std::floor(hi / coarse_size[a]));
            const int top = coarse_cells[a] - 1;
            // Along a closed axis the edge cells also hold what lies beyond them: clamp. Along
            // a periodic one, what lies beyond is another image's.
            range[a] = fluid.periodic[a]
                           ? std::array<int, 2>{std::max(0, k0), std::min(top, k1)}
                           : std::array<int, 2>{std::clamp(k0, 0, top), std::clamp(k1, 0, top)};
            inside = range[a][0] <= range[a][1];
          }
          if (!inside) continue;
          for (int k = range[2][0]; k <= range[2][1]; ++k) {
            for (int j = range[1][0]; j <= range[1][1]; ++j) {
              for (int i = range[0][0]; i <= range[0][1]; ++i)
                listed.emplace_back((k * coarse_cells[1] + j) * coarse_cells[0] + i, b);
            }
          }
        }
      }
    }
  }
  // Counting sort by coarse cell, stable: each cell's bodies in ascending order, as listed; the
  // repeats (two images of a body near one cell) are then adjacent, and dropped.
  const std::size_t coarse = static_cast<std::size_t>(coarse_cells[0]) * coarse_cells[1] *
                             static_cast<std::size_t>(coarse_cells[2]);
  coarse_first.assign(coarse + 1, 0);
  for (const auto& [cell, b] : listed) ++coarse_first[cell + 1];
  for (std::size_t c = 0; c < coarse; ++c) coarse_first[c + 1] += coarse_first[c];
  std::vector<std::uint32_t> slot(coarse_first.begin(), coarse_first.end() - 1);
  coarse_body.resize(listed.size());
  for (const auto& [cell, b] : listed) coarse_body[slot[cell]++] = b;
  std::uint32_t kept = 0, begin = 0;
  for (std::size_t c = 0; c < coarse; ++c) {
    const std::uint32_t end = coarse_first[c + 1];
    coarse_first[c] = kept;
    for (std::uint32_t e = begin; e < end; ++e) {
      if (kept == coarse_first[c] || coarse_body[kept - 1] != coarse_body[e])
        coarse_body[kept++] = coarse_body[e];
    }
    begin = end;
  }
  coarse_first[coarse] = kept;
  coarse_body.resize(kept);
  return order;
}

std::size_t BodyGrids::bytes() const {
  std::size_t b = (x.capacity() + y.capacity() + z.capacity()) * sizeof(double) +
                  bounds.capacity() * sizeof(Bounds) + ball.capacity() * 4 * sizeof(double) +
                  grid.capacity() * sizeof(GridGeometry) +
                  (coarse_first.capacity() + coarse_body.capacity()) * sizeof(std::uint32_t) +
                  groups.capacity() * sizeof(long);
  for (const CellRanges& c : cells) b += c.start.capacity() * sizeof(std::uint32_t);
  return b;
}

}  // namespace debris::sph
