// Cell-linked neighbour search and the pair buffer (physics/sph-dem.md section 3): the gathered
// neighbour sets are compared with brute force, exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "debris/sph/config.hpp"
#include "debris/sph/fluid_forces.hpp"
#include "debris/sph/geometry.hpp"
#include "debris/sph/neighbour_grid.hpp"
#include "debris/sph/pair_buffer.hpp"
#include "debris/sph/particles.hpp"
#include "debris/sph/solver.hpp"

namespace {
using namespace debris::sph;

using Axes = std::array<bool, 3>;
using Vec3 = std::array<double, 3>;

struct Points {
  std::vector<double> x, y, z;
  std::size_t size() const { return x.size(); }
};

// n points uniform in [lower, upper) (fixed seed).
Points random_points(std::size_t n, Vec3 lower, Vec3 upper, unsigned seed) {
  std::mt19937_64 rng(seed);
  Points p;
  std::vector<double>* c[3] = {&p.x, &p.y, &p.z};
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      std::uniform_real_distribution<double> u(lower[a], upper[a]);
      c[a]->push_back(u(rng));
    }
  }
  return p;
}

Points permuted(const Points& p, const std::vector<std::uint32_t>& order) {
  Points s;
  for (std::uint32_t k : order) {
    s.x.push_back(p.x[k]);
    s.y.push_back(p.y[k]);
    s.z.push_back(p.z[k]);
  }
  return s;
}

// A gathered pair: neighbour index and x_ij.
struct Hit {
  std::uint32_t j;
  double dx, dy, dz, r2;
  bool operator<(const Hit& o) const { return j < o.j; }
};

// Brute force: every j != i with |x_i - x_j| < support, by minimum image along periodic axes
// (the period exceeds twice the support, so at most one image is in reach). x_ij is formed as
// the grid does, x_i - (x_j + shift), so the comparison is exact.
std::vector<Hit> brute_force(const GridGeometry& g, const Points& p, std::size_t i,
                             double support) {
  std::vector<Hit> hits;
  const double xi[3] = {p.x[i], p.y[i], p.z[i]};
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (j == i) continue;
    const double xj[3] = {p.x[j], p.y[j], p.z[j]};
    double d[3];
    for (int a = 0; a < 3; ++a) {
      d[a] = xi[a] - xj[a];
      if (g.periodic[a]) {
        const double length = g.upper[a] - g.lower[a];
        for (double shift : {-length, length}) {
          const double ds = xi[a] - (xj[a] + shift);
          if (std::abs(ds) < std::abs(d[a])) d[a] = ds;
        }
      }
    }
    const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (r2 < support * support) {
      hits.push_back({static_cast<std::uint32_t>(j), d[0], d[1], d[2], r2});
    }
  }
  return hits;
}

std::vector<Hit> gathered(const PairBuffer& b) {
  std::vector<Hit> hits;
  for (int n = 0; n < b.count; ++n) hits.push_back({b.j[n], b.dx[n], b.dy[n], b.dz[n], b.r2[n]});
  std::sort(hits.begin(), hits.end());
  return hits;
}

// Sorts `p` by cell (returned in cell order with its ranges), and checks for every particle
// of `query` (the sorted set, possibly moved since the sort) that the gather with `reach`
// finds exactly the brute-force neighbours within `support`, once each, with the right x_ij.
// Returns the total number of pairs.
long check_against_brute_force(const GridGeometry& g, const CellRanges& ranges, const Points& query,
                               double support, double reach, const std::string& what) {
  PairBuffer buffer;
  long pairs = 0;
  for (std::size_t i = 0; i < query.size(); ++i) {
    buffer.gather(g, ranges, query.x.data(), query.y.data(), query.z.data(), query.x[i], query.y[i],
                  query.z[i], reach, support * support, static_cast<std::uint32_t>(i));
    const auto got = gathered(buffer);
    const auto want = brute_force(g, query, i, support);
    pairs += static_cast<long>(want.size());
    if (got.size() != want.size()) {
      ADD_FAILURE() << what << ": particle " << i << " at (" << query.x[i] << ", " << query.y[i]
                    << ", " << query.z[i] << ") gathers " << got.size()
                    << " neighbours, brute force " << want.size();
      return pairs;
    }
    for (std::size_t n = 0; n < got.size(); ++n) {
      if (got[n].j != want[n].j || got[n].dx != want[n].dx || got[n].dy != want[n].dy ||
          got[n].dz != want[n].dz || got[n].r2 != want[n].r2) {
        ADD_FAILURE() << what << ": particle " << i << ", neighbour " << n
                      << ": gathered j = " << got[n].j << " x_ij = (" << got[n].dx << ", "
                      << got[n].dy << ", " << got[n].dz << "), brute force j = " << want[n].j
                      << " x_ij = (" << want[n].dx << ", " << want[n].dy << ", " << want[n].dz
                      << ")";
        return pairs;
      }
    }
  }
  return pairs;
}

struct Sorted {
  Points points;
  std::vector<std::uint32_t> order, cell;
  CellRanges ranges;
};

Sorted sort(const GridGeometry& g, const Points& p) {
  Sorted s;
  s.order = sort_by_cell(g, p.x, p.y, p.z, s.cell, s.ranges);
  s.points = permuted(p, s.order);
  return s;
}

constexpr double kSupport = 0.1;
const Vec3 kLower = {-0.2, 0.1, 0.3};
const Vec3 kUpper = {0.25, 0.52, 0.67};  // 4.5, 4.2 and 3.7 supports

GridGeometry half_support_grid(Axes periodic, double max_reach = kSupport) {
  return GridGeometry::make(kLower, kUpper, periodic, 0.5 * kSupport, max_reach);
}

TEST(SphNeighbourGrid, GeometryCellsOfAtLeastTheMinimum) {
  const GridGeometry g = half_support_grid({false, false, false});
  for (int a = 0; a < 3; ++a) {
    const double length = kUpper[a] - kLower[a];
    EXPECT_EQ(g.cells[a], static_cast<int>(std::floor(length / (0.5 * kSupport)))) << a;
    EXPECT_GE(g.cell_size[a], 0.5 * kSupport);
    EXPECT_NEAR(g.cell_size[a] * g.cells[a], length, 1e-12);
  }
  EXPECT_EQ(g.cell_count(), static_cast<long>(g.cells[0]) * g.cells[1] * g.cells[2]);
  // Cells are numbered with x fastest.
  const double cx = kLower[0] + 2.5 * g.cell_size[0], cy = kLower[1] + 1.5 * g.cell_size[1],
               cz = kLower[2] + 3.5 * g.cell_size[2];
  EXPECT_EQ(g.cell_of(cx, cy, cz),
            static_cast<std::uint32_t>((3 * g.cells[1] + 1) * g.cells[0] + 2));
  // A box shorter than the minimum cell gets one cell.
  const GridGeometry one = GridGeometry::make({0, 0, 0}, {0.01, 0.01, 0.01}, {}, 1.0, 1.0);
  EXPECT_EQ(one.cell_count(), 1);
}

TEST(SphNeighbourGrid, SortIsAStableCountingSort) {
  const GridGeometry g = half_support_grid({false, false, false});
  Points p = random_points(3000, kLower, kUpper, 7);
  // Duplicate positions too: equal cells for certain.
  for (int k = 0; k < 200; ++k) {
    p.x.push_back(p.x[k]);
    p.y.push_back(p.y[k]);
    p.z.push_back(p.z[k]);
  }
  const std::size_t n = p.size();
  const Sorted s = sort(g, p);
  ASSERT_EQ(s.order.size(), n);
  ASSERT_EQ(s.cell.size(), n);
  // A permutation.
  std::vector<std::uint32_t> seen = s.order;
  std::sort(seen.begin(), seen.end());
  for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(seen[k], k);
  // Keys are the cells of the particles in the new order, non-decreasing; equal keys keep
  // the original order (stable).
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(s.cell[k], g.cell_of(p.x[s.order[k]], p.y[s.order[k]], p.z[s.order[k]]));
    if (k > 0) {
      ASSERT_LE(s.cell[k - 1], s.cell[k]);
      if (s.cell[k - 1] == s.cell[k]) {
        ASSERT_LT(s.order[k - 1], s.order[k]) << k;
      }
    }
  }
  // Ranges: cell_count + 1 entries from 0 to N, non-decreasing, cell c holds exactly
  // [start[c], start[c + 1]).
  ASSERT_EQ(s.ranges.start.size(), static_cast<std::size_t>(g.cell_count()) + 1);
  EXPECT_EQ(s.ranges.start.front(), 0u);
  EXPECT_EQ(s.ranges.start.back(), n);
  for (long c = 0; c < g.cell_count(); ++c) {
    ASSERT_LE(s.ranges.start[c], s.ranges.start[c + 1]);
    for (std::uint32_t k = s.ranges.start[c]; k < s.ranges.start[c + 1]; ++k) {
      ASSERT_EQ(s.cell[k], static_cast<std::uint32_t>(c));
    }
  }
  // Sorting a sorted set changes nothing.
  const Sorted again = sort(g, s.points);
  for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(again.order[k], k);
  // An empty set.
  const Sorted empty = sort(g, Points{});
  EXPECT_TRUE(empty.order.empty());
  EXPECT_EQ(empty.ranges.start.size(), static_cast<std::size_t>(g.cell_count()) + 1);
  EXPECT_EQ(empty.ranges.start.back(), 0u);
}

TEST(SphNeighbourGrid, GatherMatchesBruteForceInAClosedBox) {
  const GridGeometry g = half_support_grid({false, false, false});
  const Sorted s = sort(g, random_points(1500, kLower, kUpper, 11));
  const long pairs = check_against_brute_force(g, s.ranges, s.points, kSupport, kSupport, "closed");
  EXPECT_GT(pairs, 1500 * 20);  // the test is not vacuous: ~ 30 neighbours each
}

TEST(SphNeighbourGrid, GatherMatchesBruteForceWithPeriodicAxes) {
  const Axes cases[] = {
      {true, false, false}, {false, true, false}, {false, false, true}, {true, true, true}};
  for (const Axes& periodic : cases) {
    const GridGeometry g = half_support_grid(periodic);
    const Sorted s = sort(g, random_points(1500, kLower, kUpper, 13));
    const std::string what = "periodic " + std::to_string(periodic[0]) +
                             std::to_string(periodic[1]) + std::to_string(periodic[2]);
    const long pairs = check_against_brute_force(g, s.ranges, s.points, kSupport, kSupport, what);
    EXPECT_GT(pairs, 1500 * 20) << what;
  }
}

TEST(SphNeighbourGrid, NeighboursAtTheRimOfTheSphereAreFound) {
  // j at 0.999 supports from i, just past the cell faces that face i, so that its row of
  // cells comes within a hair of the sphere's rim (the row trimming must keep it): along
  // each axis both ways, and along the diagonals.
  const GridGeometry g = half_support_grid({false, false, false});
  int cases = 0;
  for (int sx = -1; sx <= 1; ++sx) {
    for (int sy = -1; sy <= 1; ++sy) {
      for (int sz = -1; sz <= 1; ++sz) {
        const int s[3] = {sx, sy, sz};
        const double norm = std::sqrt(double(sx * sx + sy * sy + sz * sz));
        if (norm == 0) continue;
        double xj[3], xi[3];
        for (int a = 0; a < 3; ++a) {
          // A cell face in the middle of the box; j 1e-4 supports beyond it, seen from i.
          const double face = kLower[a] + 3 * g.cell_size[a];
          xj[a] = face + (s[a] >= 0 ? 1e-4 : -1e-4) * kSupport;
          xi[a] = xj[a] - 0.999 * kSupport * s[a] / norm;
        }
        Points p;
        p.x = {xi[0], xj[0]};
        p.y = {xi[1], xj[1]};
        p.z = {xi[2], xj[2]};
        const Sorted sorted = sort(g, p);
        EXPECT_EQ(
            check_against_brute_force(g, sorted.ranges, sorted.points, kSupport, kSupport, "rim"),
            2)
            << "direction (" << sx << ", " << sy << ", " << sz << ")";
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 26);
}

TEST(SphNeighbourGrid, PeriodicImagesAreFoundAcrossEveryFace) {
  // Two particles a hair inside opposite faces are neighbours through the image only.
  const GridGeometry g = half_support_grid({true, true, true});
  for (int a = 0; a < 3; ++a) {
    Points p;
    Vec3 u = {0.5 * (kLower[0] + kUpper[0]), 0.5 * (kLower[1] + kUpper[1]),
              0.5 * (kLower[2] + kUpper[2])};
    Vec3 v = u;
    u[a] = kLower[a] + 0.01 * kSupport;
    v[a] = std::nextafter(kUpper[a], kLower[a]);
    for (const Vec3& q : {u, v}) {
      p.x.push_back(q[0]);
      p.y.push_back(q[1]);
      p.z.push_back(q[2]);
    }
    const Sorted s = sort(g, p);
    EXPECT_EQ(check_against_brute_force(g, s.ranges, s.points, kSupport, kSupport, "face"), 2)
        << "axis " << a;
  }
}

TEST(SphNeighbourGrid, ParticlesThatDriftedWithinTheSkinAreFound) {
  // The drift contract: after the sort every particle moves by at most d (without re-binning
  // or wrapping); a gather with reach = support + d still finds every pair within support.
  const double d = 0.15 * kSupport;
  const Axes cases[] = {{false, false, false}, {true, false, false}, {true, true, true}};
  for (const Axes& periodic : cases) {
    const GridGeometry g = half_support_grid(periodic, kSupport + d);
    // Along closed axes the particles start d inside, so that they stay in the box.
    Vec3 lo = kLower, hi = kUpper;
    for (int a = 0; a < 3; ++a) {
      if (!periodic[a]) {
        lo[a] += d;
        hi[a] -= d;
      }
    }
    Sorted s = sort(g, random_points(1500, lo, hi, 17));
    std::mt19937_64 rng(19);
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> unit;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      Vec3 dir = {normal(rng), normal(rng), normal(rng)};
      const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
      // Half of them move the full d, the rest a random fraction of it.
      const double step = (i % 2 ? 1.0 : unit(rng)) * d * (1 - 1e-12) / len;
      s.points.x[i] += step * dir[0];
      s.points.y[i] += step * dir[1];
      s.points.z[i] += step * dir[2];
    }
    const std::string what = "drift, periodic " + std::to_string(periodic[0]) +
                             std::to_string(periodic[1]) + std::to_string(periodic[2]);
    check_against_brute_force(g, s.ranges, s.points, kSupport, kSupport + d, what);
    // Without the widened reach some pair is missed (the test can see a missing pair).
    PairBuffer buffer;
    long narrow = 0, wide = 0;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      buffer.gather(g, s.ranges, s.points.x.data(), s.points.y.data(), s.points.z.data(),
                    s.points.x[i], s.points.y[i], s.points.z[i], kSupport, kSupport * kSupport,
                    static_cast<std::uint32_t>(i));
      narrow += buffer.count;
      buffer.gather(g, s.ranges, s.points.x.data(), s.points.y.data(), s.points.z.data(),
                    s.points.x[i], s.points.y[i], s.points.z[i], kSupport + d, kSupport * kSupport,
                    static_cast<std::uint32_t>(i));
      wide += buffer.count;
    }
    EXPECT_LT(narrow, wide) << what;
  }
}

TEST(SphNeighbourGrid, ParticlesOutsideAClosedAxisAreClampedAndStillFound) {
  // Particles outside the box along closed axes (fluid escaping before its removal at the end
  // of the step) are binned in the edge cells; their pairs must still all be found.
  const GridGeometry g = half_support_grid({false, false, false});
  Vec3 lo = kLower, hi = kUpper;
  for (int a = 0; a < 3; ++a) {
    lo[a] -= 0.6 * kSupport;
    hi[a] += 0.6 * kSupport;
  }
  const Points p = random_points(2500, lo, hi, 23);
  const Sorted s = sort(g, p);
  for (std::size_t k = 0; k < s.points.size(); ++k) {
    const double q[3] = {s.points.x[k], s.points.y[k], s.points.z[k]};
    std::uint32_t idx[3];
    for (int a = 0; a < 3; ++a) {
      const double c = std::floor((q[a] - kLower[a]) / g.cell_size[a]);
      idx[a] = static_cast<std::uint32_t>(std::clamp(c, 0.0, g.cells[a] - 1.0));
    }
    ASSERT_EQ(s.cell[k], (idx[2] * g.cells[1] + idx[1]) * g.cells[0] + idx[0]);
  }
  check_against_brute_force(g, s.ranges, s.points, kSupport, kSupport, "outside");
}

TEST(SphNeighbourGrid, TwoParticlesJustOutsideTheSameFaceAreNeighbours) {
  // The smallest case of the test above: both 0.3 supports below y = lower, 0.97 supports
  // apart along x, each binned in row 0 of y; j sits just past a cell boundary along x.
  const GridGeometry g = half_support_grid({false, false, false});
  const double y = kLower[1] - 0.3 * kSupport, z = 0.5 * (kLower[2] + kUpper[2]);
  const double xj = kLower[0] + 3 * g.cell_size[0] + 0.001 * kSupport;
  Points p;
  p.x = {xj - 0.97 * kSupport, xj};
  p.y = {y, y};
  p.z = {z, z};
  const Sorted s = sort(g, p);
  EXPECT_EQ(check_against_brute_force(g, s.ranges, s.points, kSupport, kSupport, "pair"), 2);
}

TEST(SphNeighbourGrid, PairBufferSkipsOnlyTheGivenIndexAndGrows) {
  const GridGeometry g = half_support_grid({false, false, false});
  // 50 particles at one point: all neighbours of each other.
  Points p;
  p.x.assign(50, 0.0);
  p.y.assign(50, 0.3);
  p.z.assign(50, 0.5);
  const Sorted s = sort(g, p);
  PairBuffer buffer;
  buffer.gather(g, s.ranges, s.points.x.data(), s.points.y.data(), s.points.z.data(), 0.0, 0.3, 0.5,
                kSupport, kSupport * kSupport, 7);
  EXPECT_EQ(buffer.count, 49);
  EXPECT_GE(buffer.j.size(), 50u);
  for (int n = 0; n < buffer.count; ++n) EXPECT_NE(buffer.j[n], 7u);
  // No index to skip (the markers): all 50.
  buffer.gather(g, s.ranges, s.points.x.data(), s.points.y.data(), s.points.z.data(), 0.0, 0.3, 0.5,
                kSupport, kSupport * kSupport, ~std::uint32_t{0});
  EXPECT_EQ(buffer.count, 50);
  // The cut is strict: r = support is out.
  buffer.gather(g, s.ranges, s.points.x.data(), s.points.y.data(), s.points.z.data(),
                0.0 + 0.5 * kSupport, 0.3, 0.5, kSupport, 0.25 * kSupport * kSupport,
                ~std::uint32_t{0});
  EXPECT_EQ(buffer.count, 0);
}

TEST(SphNeighbourGrid, MakeRejectsBadBoxes) {
  const Vec3 lo = {0, 0, 0}, hi = {1, 1, 1};
  // Empty, inverted or infinite boxes.
  EXPECT_THROW(GridGeometry::make(lo, {1, 0, 1}, {}, 0.1, 0.2), std::invalid_argument);
  EXPECT_THROW(GridGeometry::make(lo, {1, 1, -1}, {}, 0.1, 0.2), std::invalid_argument);
  EXPECT_THROW(
      GridGeometry::make(lo, {std::numeric_limits<double>::infinity(), 1, 1}, {}, 0.1, 0.2),
      std::invalid_argument);
  EXPECT_THROW(GridGeometry::make(lo, {std::nan(""), 1, 1}, {}, 0.1, 0.2), std::invalid_argument);
  // Non-positive cell or reach; too many cells.
  EXPECT_THROW(GridGeometry::make(lo, hi, {}, 0.0, 0.2), std::invalid_argument);
  EXPECT_THROW(GridGeometry::make(lo, hi, {}, 0.1, 0.0), std::invalid_argument);
  EXPECT_THROW(GridGeometry::make(lo, hi, {}, 1e-4, 0.2), std::invalid_argument);
  // A periodic axis too short for a search (cells of 0.1, reach 0.2) to stay clear of meeting
  // a cell twice: 2.5 reaches (5 cells, a search spans 6) and under 2 reaches.
  for (int a = 0; a < 3; ++a) {
    Axes periodic{};
    periodic[a] = true;
    for (double length : {0.5, 0.35, 0.1}) {
      Vec3 up = hi;
      up[a] = length;
      EXPECT_THROW(GridGeometry::make(lo, up, periodic, 0.1, 0.2), std::invalid_argument)
          << "axis " << a << " length " << length;
      EXPECT_NO_THROW(GridGeometry::make(lo, up, {}, 0.1, 0.2)) << a;  // closed: fine
    }
    Vec3 up = hi;
    up[a] = 0.8;
    EXPECT_NO_THROW(GridGeometry::make(lo, up, periodic, 0.1, 0.2)) << a;
  }
}

TEST(SphNeighbourGrid, ShortestAcceptedPeriodicBoxStillGathersExactly) {
  // Whatever `make` accepts must work: at the shortest accepted periodic length every pair is
  // found once, with the right image.
  const double support = 0.1;
  double length = 2.0 * support;
  for (; length < 10 * support; length += 0.002 * support) {
    try {
      GridGeometry::make({0, 0, 0}, {length, length, length}, {true, true, true}, 0.5 * support,
                         support);
      break;
    } catch (const std::invalid_argument&) {
    }
  }
  ASSERT_LT(length, 10 * support);
  EXPECT_GT(length, 2.0 * support);
  const GridGeometry g = GridGeometry::make({0, 0, 0}, {length, length, length}, {true, true, true},
                                            0.5 * support, support);
  const Sorted s = sort(g, random_points(600, {0, 0, 0}, {length, length, length}, 29));
  EXPECT_GT(check_against_brute_force(g, s.ranges, s.points, support, support, "shortest"),
            600 * 20);
}

TEST(SphNeighbourGrid, WrapMapsIntoTheHalfOpenRange) {
  const GridGeometry g = half_support_grid({true, true, true});
  for (int a = 0; a < 3; ++a) {
    const double length = kUpper[a] - kLower[a];
    EXPECT_NEAR(g.wrap(a, kLower[a] - 0.01), kUpper[a] - 0.01, 1e-14) << a;
    EXPECT_NEAR(g.wrap(a, kUpper[a] + 0.01), kLower[a] + 0.01, 1e-14) << a;
    EXPECT_EQ(g.wrap(a, kLower[a] + 0.3 * length), kLower[a] + 0.3 * length);
    EXPECT_EQ(g.wrap(a, kLower[a]), kLower[a]);
    EXPECT_LT(g.wrap(a, kUpper[a]), kUpper[a]);
    EXPECT_GE(g.wrap(a, kUpper[a]), kLower[a]);
  }
}

// The solver keeps the cell ranges of the last sort while the particles drift within the skin
// (section 3); a particle that crosses a periodic face in that time must still be found by its
// neighbours. A periodic lattice translated uniformly keeps its neighbour count exactly.
TEST(SphNeighbourGrid, SolverFindsPairsAcrossAPeriodicFaceBetweenSorts) {
  const double dx = 0.01;
  const int n = 11;  // 11 dx > 4 supports of 2.6 dx: periodic along every axis
  Config c;
  c.spacing = dx;
  c.fluid.sound_speed = 10.0;
  c.fluid.viscosity = 0.0;
  c.numerics.alpha = 0.0;
  c.numerics.density_diffusion = DensityDiffusion::none;
  c.gravity = {0, 0, 0};
  c.domain.lower = {0, 0, 0};
  c.domain.upper = {n * dx, n * dx, n * dx};
  c.periodic = {true, true, true};
  // The lattice sits 0.49 dx off the cell-centred one: the last plane of particles along x
  // is 0.01 dx below the upper face and crosses it in the first half step.
  Box block = c.domain;
  block.lower[0] += 0.49 * dx;
  block.upper[0] += 0.49 * dx;
  ParticleSet fluid;
  std::uint32_t next_id = 0;
  const TaitEquation eos(c.fluid.reference_density, c.fluid.sound_speed);
  ASSERT_EQ(fill_block(fluid, block, dx, eos, 0.0, false, 0, next_id),
            static_cast<std::size_t>(n * n * n));
  const double speed = 1.0;
  ParticleSolver solver(c, std::move(fluid), MarkerSet{});
  const long pairs = solver.last_pair_count();
  ASSERT_GT(pairs, 0);
  const std::size_t count = solver.fluid().size();
  solver.set_velocity(std::vector<double>(count, speed), std::vector<double>(count, 0.0),
                      std::vector<double>(count, 0.0));
  EXPECT_EQ(solver.last_pair_count(), pairs);
  // 0.06 dx per step: within the skin (0.5 * 0.1 * 2.6 dx = 0.13 dx), so the drift alone does
  // not call for a sort in this step; a correct solver sorts anyway, or otherwise copes with
  // the particles that wrapped.
  const double dt = 0.06 * dx / speed;
  solver.advance(dt);
  ASSERT_EQ(solver.fluid().size(), count);
  // The last plane along x did wrap: it now sits just above the lower face.
  const auto wrapped = std::count_if(solver.fluid().x.begin(), solver.fluid().x.end(),
                                     [&](double x) { return x < 0.1 * dx; });
  ASSERT_EQ(wrapped, n * n);
  EXPECT_EQ(solver.last_pair_count(), pairs)
      << "pairs lost after particles wrapped across the periodic face between sorts";
}

}  // namespace

// The groups that skip the wall markers (groups_near_markers) have none within the support of
// any particle they may hold: particles lie in the group's cells, or up to the drift allowed
// between sorts outside them. Checked against every marker by distance, on a closed grid and on
// one periodic in x and y, with markers in a slab, in a blob, and outside a closed face.
// The box that the particles of the pair loop's group (or span) of `cells` cells starting at
// cell c may span: its cells (fewer at the row's end), widened by the drift allowed since the
// sort.
std::pair<std::array<double, 3>, std::array<double, 3>> group_box(const GridGeometry& g, long c,
                                                                  double drift,
                                                                  long cells = kGroupCells) {
  const long ix = c % g.cells[0], iy = c / g.cells[0] % g.cells[1],
             iz = c / g.cells[0] / g.cells[1];
  const long last = std::min<long>(ix + cells, g.cells[0]);
  return {
      {g.lower[0] + ix * g.cell_size[0] - drift, g.lower[1] + iy * g.cell_size[1] - drift,
       g.lower[2] + iz * g.cell_size[2] - drift},
      {g.lower[0] + last * g.cell_size[0] + drift, g.lower[1] + (iy + 1) * g.cell_size[1] + drift,
       g.lower[2] + (iz + 1) * g.cell_size[2] + drift}};
}

TEST(SphNeighbourGrid, GroupsFarFromTheMarkersHaveNoMarkerInReach) {
  constexpr double kSkin = 0.4;
  const double reach = kSupport * (1 + 0.5 * kSkin), drift = reach - kSupport;
  for (const Axes periodic : {Axes{false, false, false}, Axes{true, true, false}}) {
    // A box of 12 x 10 x 10 supports, so that the reach leaves part of it far from the markers.
    const Vec3 lower = kLower, upper{kLower[0] + 1.2, kLower[1] + 1.0, kLower[2] + 1.0};
    const GridGeometry g = GridGeometry::make(lower, upper, periodic, 0.5 * kSupport, reach);
    Points m = random_points(400, lower, {upper[0], upper[1], lower[2] + 0.3 * kSupport}, 3);
    const Points blob = random_points(100, {0.3, 0.5, 0.8}, {0.35, 0.55, 0.85}, 5);
    const Points outside = random_points(50, {lower[0] - 0.2 * kSupport, 0.4, 0.6},
                                         {lower[0] - 0.1 * kSupport, 0.6, 0.7}, 9);
    for (const Points* extra : {&blob, &outside}) {
      m.x.insert(m.x.end(), extra->x.begin(), extra->x.end());
      m.y.insert(m.y.end(), extra->y.begin(), extra->y.end());
      m.z.insert(m.z.end(), extra->z.begin(), extra->z.end());
    }
    const Sorted s = sort(g, m);
    const std::vector<std::uint8_t> near = groups_near_markers(g, s.ranges, reach);
    ASSERT_EQ(near.size(), static_cast<std::size_t>(g.cell_count()));
    const auto gap = [&](int a, double v, double lo, double hi) {
      // Distance from v to [lo, hi] along axis a, by the nearest image where periodic.
      const double length = g.upper[a] - g.lower[a];
      double best = std::numeric_limits<double>::infinity();
      for (double shift : {-length, 0.0, length}) {
        if (shift != 0 && !g.periodic[a]) continue;
        const double w = v + shift;
        best = std::min(best, w < lo ? lo - w : w > hi ? w - hi : 0.0);
      }
      return best;
    };
    long skipped = 0;
    for (long c = 0; c < g.cell_count(); ++c) {
      const auto [lo, hi] = group_box(g, c, drift);
      bool in_reach = false;
      for (std::size_t k = 0; k < s.points.size() && !in_reach; ++k) {
        const double dx = gap(0, s.points.x[k], lo[0], hi[0]);
        const double dy = gap(1, s.points.y[k], lo[1], hi[1]);
        const double dz = gap(2, s.points.z[k], lo[2], hi[2]);
        in_reach = dx * dx + dy * dy + dz * dz < kSupport * kSupport;
      }
      if (in_reach) {
        ASSERT_EQ(near[c], 1) << "cell " << c;
      }
      skipped += near[c] == 0;
    }
    // The mask is not vacuous: a good part of the grid skips the markers.
    EXPECT_GT(skipped, g.cell_count() / 5);
  }
}

// The body markers a span of fluid cells packs (physics/sph-dem.md section 10.2) are exactly
// the markers and periodic images within the support of the span's box, for a span starting at
// every cell of the grid: bodies inside the box, across a periodic face, across a periodic edge,
// partly below a closed face (markers clamped into its edge cells), and small ones scattered.
// Markers are given about their body's centre wrapped into the grid, bodies interleaved in the
// input.
TEST(SphNeighbourGrid, BodyMarkersPackedForAGroupAreExactlyThoseInReach) {
  // The largest skin the solver accepts: its groups' particles drift up to a cell.
  constexpr double kSkin = 1.0;
  const double reach = kSupport * (1 + 0.5 * kSkin), drift = reach - kSupport;
  for (const Axes periodic : {Axes{false, false, false}, Axes{true, true, false}}) {
    const Vec3 lower = kLower, upper{kLower[0] + 1.2, kLower[1] + 0.8, kLower[2] + 0.8};
    const GridGeometry g = GridGeometry::make(lower, upper, periodic, 0.5 * kSupport, reach);
    std::vector<Vec3> centres{{lower[0] + 0.5, lower[1] + 0.4, lower[2] + 0.4},
                              {lower[0] + 0.02, lower[1] + 0.4, lower[2] + 0.5},
                              {upper[0] - 0.03, upper[1] - 0.01, lower[2] + 0.3},
                              {lower[0] + 0.8, lower[1] + 0.2, lower[2] + 0.03}};
    std::vector<double> spread(centres.size(), 0.08);
    // And small bodies scattered, some just past a coarse cell from a group.
    std::mt19937_64 rng(11);
    const Points small = random_points(40, lower, upper, 13);
    for (std::size_t b = 0; b < small.size(); ++b) {
      centres.push_back({small.x[b], small.y[b], small.z[b]});
      spread.push_back(0.01);
    }
    std::vector<std::uint32_t> body;
    std::vector<double> px, py, pz;
    for (int k = 0; k < 800; ++k) {
      const std::uint32_t b = static_cast<std::uint32_t>(k % centres.size());
      std::uniform_real_distribution<double> u(-spread[b], spread[b]);
      body.push_back(b);
      px.push_back(centres[b][0] + u(rng));
      py.push_back(centres[b][1] + u(rng));
      pz.push_back(centres[b][2] + u(rng));
    }
    BodyGrids grids;
    const std::vector<std::uint32_t> order =
        grids.sort(g, body, px, py, pz, centres.size(), kSupport, static_cast<int>(kBodySpanCells));
    // By body, stable within a cell of the body's grid.
    for (std::size_t k = 1; k < order.size(); ++k) {
      ASSERT_LE(body[order[k - 1]], body[order[k]]);
      ASSERT_EQ(grids.x[k], px[order[k]]);
    }
    using Candidate = std::array<double, 4>;  // index, then the position with its shift
    CellCandidates c;
    long groups_with_markers = 0;
    for (long cell = 0; cell < g.cell_count(); ++cell) {
      const auto [lo, hi] = group_box(g, cell, drift, kBodySpanCells);
      c.pack(g, grids, static_cast<std::uint32_t>(cell), lo, hi, kSupport);
      std::vector<Candidate> packed, expected;
      for (int n = 0; n < c.count; ++n)
        packed.push_back({static_cast<double>(c.j[n]), c.x[n], c.y[n], c.z[n]});
      for (std::size_t k = 0; k < grids.x.size(); ++k) {
        const Vec3 p{grids.x[k], grids.y[k], grids.z[k]};
        for (double sx : {0.0, -(upper[0] - lower[0]), upper[0] - lower[0]}) {
          for (double sy : {0.0, -(upper[1] - lower[1]), upper[1] - lower[1]}) {
            if ((sx != 0 && !periodic[0]) || (sy != 0 && !periodic[1])) continue;
            const Vec3 q{p[0] + sx, p[1] + sy, p[2]};
            double d2 = 0;
            for (int a = 0; a < 3; ++a) {
              const double gap = std::max({lo[a] - q[a], q[a] - hi[a], 0.0});
              d2 += gap * gap;
            }
            if (d2 < kSupport * kSupport)
              expected.push_back({static_cast<double>(k), q[0], q[1], q[2]});
          }
        }
      }
      std::sort(packed.begin(), packed.end());
      std::sort(expected.begin(), expected.end());
      ASSERT_EQ(packed, expected) << "span at cell " << cell;
      groups_with_markers += !expected.empty();
    }
    // Not vacuous: many spans meet markers, and some (over a hundred) do not.
    EXPECT_GT(groups_with_markers, g.cell_count() / 20);
    EXPECT_GT(g.cell_count() - groups_with_markers, g.cell_count() / 50);
  }
}

// pack_within keeps, in pack's order, exactly pack's candidates within the reach of the box
// (the markers' groups: small boxes, many cells around them), with their periodic shifts.
TEST(SphNeighbourGrid, PackWithinKeepsPacksCandidatesInReachOfTheBoxInOrder) {
  const double reach = 1.2 * kSupport;
  for (const Axes periodic : {Axes{false, false, false}, Axes{true, true, true}}) {
    const GridGeometry g = half_support_grid(periodic, reach);
    const Sorted s = sort(g, random_points(3000, kLower, kUpper, 17));
    const Points boxes = random_points(60, kLower, kUpper, 19);
    CellCandidates all, within;
    long dropped = 0, kept = 0;
    for (std::size_t b = 0; b < boxes.size(); ++b) {
      // Boxes from a point to half a support wide, some at the faces of the domain.
      const double w = 0.05 * kSupport * static_cast<double>(b % 11);
      const Vec3 lo{boxes.x[b], boxes.y[b], b % 7 == 0 ? kLower[2] : boxes.z[b]};
      const Vec3 hi{lo[0] + w, lo[1] + 0.5 * w, std::min(lo[2] + w, kUpper[2])};
      all.pack(g, s.ranges, s.points.x.data(), s.points.y.data(), s.points.z.data(), lo, hi, reach);
      within.pack_within(g, s.ranges, s.points.x.data(), s.points.y.data(), s.points.z.data(), lo,
                         hi, reach);
      std::vector<std::array<double, 4>> expected, got;
      for (int n = 0; n < all.count; ++n) {
        const Vec3 q{all.x[n], all.y[n], all.z[n]};
        double d2 = 0;
        for (int a = 0; a < 3; ++a) {
          const double gap = std::max({lo[a] - q[a], q[a] - hi[a], 0.0});
          d2 += gap * gap;
        }
        if (d2 < reach * reach) {
          expected.push_back({static_cast<double>(all.j[n]), q[0], q[1], q[2]});
        } else {
          ++dropped;
        }
      }
      for (int n = 0; n < within.count; ++n)
        got.push_back({static_cast<double>(within.j[n]), within.x[n], within.y[n], within.z[n]});
      ASSERT_EQ(got, expected) << "box " << b;
      kept += static_cast<long>(got.size());
    }
    // Not vacuous: the cells around a box hold many points beyond its reach.
    EXPECT_GT(kept, 0);
    EXPECT_GT(dropped, kept / 5);
  }
}

// The selection from packed candidates against the plain test r^2 < support^2 and j != skip,
// in packing order, for every count from 0 to 40 (each remainder of the 8-wide blocks) and
// with the skipped index in the blocks and in the last, partial one.
TEST(SphNeighbourGrid, SelectKeepsExactlyTheCandidatesWithinTheSupportInOrder) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.5 * kSupport, 1.5 * kSupport);
  const double support2 = kSupport * kSupport;
  long hits_seen = 0, skipped = 0;
  for (int count = 0; count <= 40; ++count) {
    CellCandidates c;
    c.reserve(static_cast<std::size_t>(count));
    for (int k = 0; k < count; ++k) {
      c.j[k] = static_cast<std::uint32_t>(100 + 3 * k);
      c.x[k] = u(rng);
      c.y[k] = u(rng);
      c.z[k] = u(rng);
    }
    c.count = count;
    // Skip the candidate at each position in turn, moved within the support, or none.
    for (int at = 0; at <= count; ++at) {
      const double xi = 0.2 * u(rng), yi = 0.2 * u(rng), zi = 0.2 * u(rng);
      const std::uint32_t skip = at < count ? c.j[at] : ~std::uint32_t{0};
      if (at < count) {
        c.x[at] = xi + 0.3 * kSupport;
        c.y[at] = yi;
        c.z[at] = zi;
      }
      c.select(xi, yi, zi, support2, skip);
      std::vector<std::uint32_t> expected;
      for (int k = 0; k < count; ++k) {
        const double dx = xi - c.x[k], dy = yi - c.y[k], dz = zi - c.z[k];
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < support2 && c.j[k] != skip) expected.push_back(static_cast<std::uint32_t>(k));
        skipped += r2 < support2 && c.j[k] == skip;
      }
      ASSERT_EQ(std::vector<std::uint32_t>(c.hit.begin(), c.hit.begin() + c.hits), expected)
          << count << " candidates, skipping position " << at;
      hits_seen += c.hits;
    }
  }
  // Not vacuous: hits, and a skipped candidate within the support at every position.
  EXPECT_GT(hits_seen, 1000);
  EXPECT_EQ(skipped, 40 * 41 / 2);
}
