// Cell-linked list by counting sort (physics/sph-dem.md section 3).
#include "debris/sph/neighbour_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace debris::sph {

GridGeometry GridGeometry::make(std::array<double, 3> lower, std::array<double, 3> upper,
                                std::array<bool, 3> periodic, double min_cell, double max_reach) {
  GridGeometry g;
  g.lower = lower;
  g.upper = upper;
  g.periodic = periodic;
  if (!(min_cell > 0) || !(max_reach > 0)) {
    throw std::invalid_argument("neighbour grid: cell size and reach must be > 0");
  }
  for (int a = 0; a < 3; ++a) {
    const double length = upper[a] - lower[a];
    if (!(length > 0) || !std::isfinite(length)) {
      throw std::invalid_argument("neighbour grid: empty or infinite box along axis " +
                                  std::to_string(a));
    }
    const double count = std::max(1.0, std::floor(length / min_cell));
    if (count > 1 << 20) throw std::invalid_argument("neighbour grid: too many cells");
    g.cells[a] = static_cast<int>(count);
    g.cell_size[a] = length / count;
    // A search spans at most floor(2 reach / cell) + 2 cells; more than the period would meet
    // a cell twice.
    if (periodic[a] && std::floor(2.0 * max_reach / g.cell_size[a]) + 2 > count) {
      throw std::invalid_argument(
          "neighbour grid: a periodic axis must be longer than about 3.3 kernel supports "
          "(axis " +
          std::to_string(a) + ", length " + std::to_string(length) + " m)");
    }
  }
  if (static_cast<double>(g.cells[0]) * g.cells[1] * g.cells[2] > 4e9) {
    throw std::invalid_argument("neighbour grid: too many cells");
  }
  return g;
}

std::uint32_t GridGeometry::cell_of(double x, double y, double z) const {
  const double p[3] = {x, y, z};
  std::uint32_t k[3];
  for (int a = 0; a < 3; ++a) {
    const double s = std::floor((p[a] - lower[a]) / cell_size[a]);
    k[a] = static_cast<std::uint32_t>(std::clamp(s, 0.0, static_cast<double>(cells[a] - 1)));
  }
  return (k[2] * cells[1] + k[1]) * cells[0] + k[0];
}

double GridGeometry::wrap(int axis, double v) const {
  const double length = upper[axis] - lower[axis];
  if (v < lower[axis]) v += length;
  if (v >= upper[axis]) v -= length;
  return std::clamp(v, lower[axis], std::nextafter(upper[axis], lower[axis]));
}

std::vector<std::uint32_t> sort_by_cell(const GridGeometry& g, const std::vector<double>& x,
                                        const std::vector<double>& y, const std::vector<double>& z,
                                        std::vector<std::uint32_t>& cell, CellRanges& ranges) {
  const std::size_t n = x.size();
  const std::size_t cells = static_cast<std::size_t>(g.cell_count());
  std::vector<std::uint32_t> key(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) key[i] = g.cell_of(x[i], y[i], z[i]);
  // Counting sort: counts, exclusive prefix sum, stable placement.
  ranges.start.assign(cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++ranges.start[key[i] + 1];
  for (std::size_t c = 0; c < cells; ++c) ranges.start[c + 1] += ranges.start[c];
  std::vector<std::uint32_t> next(ranges.start.begin(), ranges.start.end() - 1);
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[next[key[i]]++] = static_cast<std::uint32_t>(i);
  cell.resize(n);
  for (std::size_t k = 0; k < n; ++k) cell[k] = key[order[k]];
  return order;
}

}  // namespace debris::sph
