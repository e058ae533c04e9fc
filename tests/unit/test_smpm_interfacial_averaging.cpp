// Adaptive interfacial averaging of the SMPM (physics/depth-integrated.md section 4.3): at an
// interface pair (r1 | r2) with C0 = |h(r2) - h(r1)| / |h(r2) + h(r1)| > 0.01, pairs dry on both
// sides skipped, q(r1) = q(r2) = 1/2 (q(r1 - 1) + q(r2 + 1)) for h, hu and hv; four-subdomain
// corners take the mean of their 8 nearest interior neighbours when C0 over the 4 copies exceeds
// 0.01. Checked on the module and through SpectralSolver::advance (end of step: filter ->
// averaging -> limiter -> dry threshold, section 4.4), where it is not conservative.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <vector>

#include "debris/shallow/config.hpp"
#include "debris/shallow/smpm/interfacial_averaging.hpp"
#include "debris/shallow/smpm/solver.hpp"
#include "debris/terrain/surface.hpp"

namespace {
using namespace debris;
using namespace debris::shallow::smpm;

constexpr double kThreshold = 0.01;  // C0 > 0.01 (section 4.3)

// Sub_x x Sub_y subdomains of (N+1)^2 nodes, value index ((e (N+1)) + j) (N+1) + i.
struct Layout {
  int n, sub_x, sub_y;
  double h_dry;
  InterfaceGrid grid() const { return {n, sub_x, sub_y, h_dry}; }
  int subdomains() const { return sub_x * sub_y; }
  long size() const { return static_cast<long>(subdomains()) * (n + 1) * (n + 1); }
  long at(int e, int i, int j) const { return (static_cast<long>(e) * (n + 1) + j) * (n + 1) + i; }
};

struct State {
  std::vector<double> h, hu, hv;
};

// A wet state with node-to-node variation (so that a neighbour mean differs from the node's own
// value) and a step of `jump` per subdomain in h: every interface has C0 well above 0.01 for
// jump = 0.5.
State wavy_state(const Layout& l, double jump) {
  State s;
  for (int e = 0; e < l.subdomains(); ++e) {
    for (int j = 0; j <= l.n; ++j) {
      for (int i = 0; i <= l.n; ++i) {
        const double t = 1.3 * i + 2.1 * j + 0.7 * e;
        s.h.push_back(1.0 + jump * e + 0.1 * std::sin(t));
        s.hu.push_back(0.3 * std::cos(t + 0.4) - 0.05 * e);
        s.hv.push_back(-0.2 * std::sin(1.7 * t) + 0.03 * e);
      }
    }
  }
  return s;
}

// The module as the solver's end_of_step() drives it: copy every subdomain into a scratch copy
// (NaN beforehand, so that anything not copied shows), then average every subdomain, reading the
// scratch copy and writing the state, in the given subdomain order.
State averaged(const Layout& l, const State& in, bool reverse_order = false) {
  const InterfaceGrid g = l.grid();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  State scratch{std::vector<double>(l.size(), nan), std::vector<double>(l.size(), nan),
                std::vector<double>(l.size(), nan)};
  State out = in;
  for (int e = 0; e < l.subdomains(); ++e) {
    copy_subdomain(g, out.h.data(), scratch.h.data(), e);
    copy_subdomain(g, out.hu.data(), scratch.hu.data(), e);
    copy_subdomain(g, out.hv.data(), scratch.hv.data(), e);
  }
  for (int k = 0; k < l.subdomains(); ++k) {
    const int e = reverse_order ? l.subdomains() - 1 - k : k;
    average_interfaces(g, {scratch.h.data(), scratch.hu.data(), scratch.hv.data()},
                       {out.h.data(), out.hu.data(), out.hv.data()}, e);
  }
  return out;
}

// A node (subdomain, i, j).
struct Node {
  int e, i, j;
};

// The rule of section 4.3 written out independently of the module: checks `after` against
// `before` at every node and returns the number of node copies that were averaged. Pairs must
// match 1/2 (q(r1 - 1) + q(r2 + 1)) bitwise; corners must match the mean of the 8 neighbours to
// round-off (the summation order is not specified) and all four copies must agree bitwise; every
// other node must be unchanged bitwise.
int expect_rule(const Layout& l, const State& before, const State& after) {
  const int n = l.n;
  int averaged_copies = 0;
  const auto inward = [n](int a) { return a == 0 ? 1 : n - 1; };
  for (int e = 0; e < l.subdomains(); ++e) {
    const int ex = e % l.sub_x, ey = e / l.sub_x;
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) {
        const long c = l.at(e, i, j);
        // Neighbour subdomain offsets across the x face and the y face this node lies on.
        const int dx = (i == 0 && ex > 0) ? -1 : (i == n && ex < l.sub_x - 1) ? 1 : 0;
        const int dy = (j == 0 && ey > 0) ? -1 : (j == n && ey < l.sub_y - 1) ? 1 : 0;
        std::vector<Node> copies{{e, i, j}}, neighbours;
        if (dx != 0 && dy != 0) {  // four-subdomain corner
          copies.push_back({e + dx, n - i, j});
          copies.push_back({e + dy * l.sub_x, i, n - j});
          copies.push_back({e + dx + dy * l.sub_x, n - i, n - j});
          for (const Node& k : copies) {
            neighbours.push_back({k.e, inward(k.i), k.j});
            neighbours.push_back({k.e, k.i, inward(k.j)});
          }
        } else if (dx != 0) {  // pair across an x face: interior neighbours along x
          copies.push_back({e + dx, n - i, j});
          for (const Node& k : copies) neighbours.push_back({k.e, inward(k.i), k.j});
        } else if (dy != 0) {  // pair across a y face
          copies.push_back({e + dy * l.sub_x, i, n - j});
          for (const Node& k : copies) neighbours.push_back({k.e, k.i, inward(k.j)});
        }
        bool average = false;
        if (copies.size() > 1) {
          double lo = before.h[l.at(e, i, j)], hi = lo;
          for (const Node& k : copies) {
            lo = std::min(lo, before.h[l.at(k.e, k.i, k.j)]);
            hi = std::max(hi, before.h[l.at(k.e, k.i, k.j)]);
          }
          average = hi >= l.h_dry && (hi - lo) / std::abs(hi + lo) > kThreshold;
        }
        const std::vector<double>* fields_before[3] = {&before.h, &before.hu, &before.hv};
        const std::vector<double>* fields_after[3] = {&after.h, &after.hu, &after.hv};
        for (int f = 0; f < 3; ++f) {
          const std::vector<double>& b = *fields_before[f];
          const std::vector<double>& a = *fields_after[f];
          const auto where = [&] {
            return testing::Message()
                   << "field " << f << ", subdomain " << e << ", node (" << i << ", " << j << ")";
          };
          if (!average) {
            EXPECT_EQ(a[c], b[c]) << where() << " must be unchanged";
          } else if (neighbours.size() == 2) {
            const double expected =
                0.5 * (b[l.at(neighbours[0].e, neighbours[0].i, neighbours[0].j)] +
                       b[l.at(neighbours[1].e, neighbours[1].i, neighbours[1].j)]);
            EXPECT_EQ(a[c], expected) << where() << ": 1/2 (q(r1 - 1) + q(r2 + 1))";
          } else {
            double sum = 0, scale = 0;
            for (const Node& k : neighbours) {
              sum += b[l.at(k.e, k.i, k.j)];
              scale = std::max(scale, std::abs(b[l.at(k.e, k.i, k.j)]));
            }
            EXPECT_NEAR(a[c], sum / 8, 1e-15 * scale) << where() << ": mean of 8 neighbours";
            for (const Node& k : copies) {
              EXPECT_EQ(a[c], a[l.at(k.e, k.i, k.j)]) << where() << ": corner copies differ";
            }
          }
        }
        averaged_copies += average;
      }
    }
  }
  return averaged_copies;
}

TEST(SmpmInterfacialAveraging, CopySubdomainCopiesExactlyThatSubdomain) {
  const Layout l{4, 2, 2, 1e-6};
  std::vector<double> from(l.size()), to(l.size(), -1.0);
  for (long c = 0; c < l.size(); ++c) from[c] = 0.25 * c;
  copy_subdomain(l.grid(), from.data(), to.data(), 2);
  for (long c = 0; c < l.size(); ++c) {
    const bool inside = c >= l.at(2, 0, 0) && c < l.at(3, 0, 0);
    EXPECT_EQ(to[c], inside ? from[c] : -1.0) << c;
  }
}

TEST(SmpmInterfacialAveraging, JumpAcrossAnXInterfaceAveragesBothCopies) {
  const Layout l{4, 2, 1, 1e-6};
  const int n = l.n;
  const State before = wavy_state(l, 0.5);
  const State after = averaged(l, before);
  const std::vector<double> State::*fields[3] = {&State::h, &State::hu, &State::hv};
  for (int j = 0; j <= n; ++j) {  // the interface: (N, j) of subdomain 0 | (0, j) of subdomain 1
    const double h1 = before.h[l.at(0, n, j)], h2 = before.h[l.at(1, 0, j)];
    ASSERT_GT(std::abs(h2 - h1) / std::abs(h2 + h1), 0.1);
    for (const auto f : fields) {
      const double expected = 0.5 * ((before.*f)[l.at(0, n - 1, j)] + (before.*f)[l.at(1, 1, j)]);
      EXPECT_EQ((after.*f)[l.at(0, n, j)], expected) << j;
      EXPECT_EQ((after.*f)[l.at(1, 0, j)], expected) << j;
      EXPECT_NE((before.*f)[l.at(0, n, j)], expected) << j;  // the data make a difference
    }
  }
  // Interior nodes and the domain-boundary nodes off the interface are untouched.
  for (int e = 0; e < 2; ++e) {
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) {
        if ((e == 0 && i == n) || (e == 1 && i == 0)) continue;
        const long c = l.at(e, i, j);
        EXPECT_EQ(after.h[c], before.h[c]);
        EXPECT_EQ(after.hu[c], before.hu[c]);
        EXPECT_EQ(after.hv[c], before.hv[c]);
      }
    }
  }
  EXPECT_EQ(expect_rule(l, before, after), 2 * (n + 1));
}

TEST(SmpmInterfacialAveraging, JumpAcrossAYInterfaceAveragesBothCopies) {
  const Layout l{4, 1, 2, 1e-6};
  const int n = l.n;
  const State before = wavy_state(l, 0.5);
  const State after = averaged(l, before);
  const std::vector<double> State::*fields[3] = {&State::h, &State::hu, &State::hv};
  for (int i = 0; i <= n; ++i) {  // the interface: (i, N) of subdomain 0 | (i, 0) of subdomain 1
    for (const auto f : fields) {
      const double expected = 0.5 * ((before.*f)[l.at(0, i, n - 1)] + (before.*f)[l.at(1, i, 1)]);
      EXPECT_EQ((after.*f)[l.at(0, i, n)], expected) << i;
      EXPECT_EQ((after.*f)[l.at(1, i, 0)], expected) << i;
      EXPECT_NE((before.*f)[l.at(0, i, n)], expected) << i;
    }
  }
  EXPECT_EQ(expect_rule(l, before, after), 2 * (n + 1));  // and nothing else changed
}

TEST(SmpmInterfacialAveraging, JumpBelowTheThresholdChangesNothing) {
  // Subdomain 1's interface copies set so that C0 = c exactly up to round-off: c = 0.0095 leaves
  // every node alone (bitwise), c = 0.0105 averages every pair. Along x and along y.
  for (const Layout l : {Layout{4, 2, 1, 1e-6}, Layout{4, 1, 2, 1e-6}}) {
    const int n = l.n;
    for (const double c0 : {0.0095, 0.0105}) {
      SCOPED_TRACE(testing::Message() << l.sub_x << " x " << l.sub_y << ", C0 = " << c0);
      State before = wavy_state(l, 0.0);
      for (int t = 0; t <= n; ++t) {
        const long r1 = l.sub_x == 2 ? l.at(0, n, t) : l.at(0, t, n);
        const long r2 = l.sub_x == 2 ? l.at(1, 0, t) : l.at(1, t, 0);
        before.h[r2] = before.h[r1] * (1 + c0) / (1 - c0);  // C0 = (h2 - h1) / (h2 + h1)
      }
      const State after = averaged(l, before);
      if (c0 < kThreshold) {
        EXPECT_EQ(after.h, before.h);
        EXPECT_EQ(after.hu, before.hu);
        EXPECT_EQ(after.hv, before.hv);
      }
      EXPECT_EQ(expect_rule(l, before, after), c0 < kThreshold ? 0 : 2 * (n + 1));
    }
  }
}

TEST(SmpmInterfacialAveraging, PairsDryOnBothSidesAreSkipped) {
  // h_dry = 1e-3; the interface copies are dry (1e-4 | 8e-4, C0 = 0.78) with momentum left on
  // them, and the whole state dry or only the copies: nothing changes. One side wet (2e-3) is
  // averaged.
  const Layout l{4, 2, 1, 1e-3};
  const int n = l.n;
  for (const bool interior_wet : {false, true}) {
    for (const bool one_side_wet : {false, true}) {
      SCOPED_TRACE(testing::Message()
                   << "interior wet " << interior_wet << ", one side wet " << one_side_wet);
      State before = wavy_state(l, 0.5);
      if (!interior_wet) {
        for (double& h : before.h) h *= 2e-4;  // < 0.33 h_dry everywhere
      }
      for (int j = 0; j <= n; ++j) {
        before.h[l.at(0, n, j)] = 1e-4;
        before.h[l.at(1, 0, j)] = one_side_wet ? 2e-3 : 8e-4;
      }
      const State after = averaged(l, before);
      if (!one_side_wet) {
        EXPECT_EQ(after.h, before.h);
        EXPECT_EQ(after.hu, before.hu);
        EXPECT_EQ(after.hv, before.hv);
      }
      EXPECT_EQ(expect_rule(l, before, after), one_side_wet ? 2 * (n + 1) : 0);
    }
  }
}

TEST(SmpmInterfacialAveraging, FourSubdomainCornerTakesTheMeanOfItsEightNeighbours) {
  // 2 x 2: the vertex is (N, N) of 0, (0, N) of 1, (N, 0) of 2, (0, 0) of 3. Dyadic data (k/64)
  // make every sum exact, so the mean of the 8 neighbours is exact in any order.
  const Layout l{4, 2, 2, 1e-6};
  const int n = l.n;
  State before = wavy_state(l, 0.5);
  for (std::vector<double>* a : {&before.h, &before.hu, &before.hv}) {
    for (double& v : *a) v = std::round(v * 64) / 64;
  }
  const State after = averaged(l, before);
  const Node corner[4] = {{0, n, n}, {1, 0, n}, {2, n, 0}, {3, 0, 0}};
  const Node neighbours[8] = {{0, n - 1, n}, {0, n, n - 1}, {1, 1, n}, {1, 0, n - 1},
                              {2, n - 1, 0}, {2, n, 1},     {3, 1, 0}, {3, 0, 1}};
  double lo = before.h[l.at(0, n, n)], hi = lo;
  for (const Node& k : corner) {
    lo = std::min(lo, before.h[l.at(k.e, k.i, k.j)]);
    hi = std::max(hi, before.h[l.at(k.e, k.i, k.j)]);
  }
  ASSERT_GT((hi - lo) / (hi + lo), 0.1);
  const std::vector<double> State::*fields[3] = {&State::h, &State::hu, &State::hv};
  for (const auto f : fields) {
    double sum = 0;
    for (const Node& k : neighbours) sum += (before.*f)[l.at(k.e, k.i, k.j)];
    for (const Node& k : corner) {
      EXPECT_EQ((after.*f)[l.at(k.e, k.i, k.j)], sum / 8) << "copy in subdomain " << k.e;
    }
  }
  // Four faces of N pairs each (the vertex excluded) plus the 4 corner copies; nothing else.
  EXPECT_EQ(expect_rule(l, before, after), 4 * 2 * n + 4);
  // Non-dyadic data: the four copies still agree bitwise (one summation order for all).
  const State wavy = wavy_state(l, 0.5);
  EXPECT_EQ(expect_rule(l, wavy, averaged(l, wavy)), 4 * 2 * n + 4);
}

TEST(SmpmInterfacialAveraging, CornerBelowTheThresholdOrDryIsLeftAlone) {
  // The faces have large jumps (their pairs are averaged); the four corner copies are wet within
  // C0 = 0.015 / 2.015 = 0.0074, or dry (h_dry = 1e-3) with C0 = 0.43.
  const Layout l{4, 2, 2, 1e-3};
  const int n = l.n;
  const Node corner[4] = {{0, n, n}, {1, 0, n}, {2, n, 0}, {3, 0, 0}};
  for (const bool dry : {false, true}) {
    SCOPED_TRACE(dry ? "dry corner" : "small corner jump");
    State before = wavy_state(l, 0.5);
    for (int c = 0; c < 4; ++c) {
      before.h[l.at(corner[c].e, corner[c].i, corner[c].j)] =
          dry ? 1e-4 * (1.0 + 0.5 * c) : 1.0 + 0.005 * c;
    }
    const State after = averaged(l, before);
    for (const Node& k : corner) {
      const long c = l.at(k.e, k.i, k.j);
      EXPECT_EQ(after.h[c], before.h[c]);
      EXPECT_EQ(after.hu[c], before.hu[c]);
      EXPECT_EQ(after.hv[c], before.hv[c]);
    }
    EXPECT_EQ(expect_rule(l, before, after), 4 * 2 * n);
  }
}

TEST(SmpmInterfacialAveraging, SubdomainsAreIndependentOfEachOtherAndOfTheirOrder) {
  // 3 x 3 at N = 3 (four interior vertices, a subdomain with a corner at each of its vertices):
  // the rule holds everywhere, any subdomain order gives the same bits (the solver runs them in
  // parallel), and one call writes only its own subdomain's nodes.
  const Layout l{3, 3, 3, 1e-6};
  const State before = wavy_state(l, 0.3);
  const State forward = averaged(l, before), backward = averaged(l, before, true);
  // 12 faces: the 8 touching the domain boundary hold N pairs, the 4 around the centre N - 1.
  EXPECT_EQ(expect_rule(l, before, forward), 2 * (8 * l.n + 4 * (l.n - 1)) + 4 * 4);
  EXPECT_EQ(forward.h, backward.h);
  EXPECT_EQ(forward.hu, backward.hu);
  EXPECT_EQ(forward.hv, backward.hv);
  const int e = 4;  // the centre
  State one = before;
  average_interfaces(l.grid(), {before.h.data(), before.hu.data(), before.hv.data()},
                     {one.h.data(), one.hu.data(), one.hv.data()}, e);
  for (long c = 0; c < l.size(); ++c) {
    const bool own = c >= l.at(e, 0, 0) && c < l.at(e + 1, 0, 0);
    EXPECT_EQ(one.h[c], own ? forward.h[c] : before.h[c]) << c;
    EXPECT_EQ(one.hu[c], own ? forward.hu[c] : before.hu[c]) << c;
    EXPECT_EQ(one.hv[c], own ? forward.hv[c] : before.hv[c]) << c;
  }
}

// ---- through the solver ------------------------------------------------------------------------

// Horizontal plane, frictionless, constant k = 1, slip walls, SSP-RK(4,3) with C = 0.5.
shallow::Config solver_config(double x0, double x1, double y0, double y1, int order, int sub_x,
                              int sub_y, bool averaging,
                              std::function<double(double, double)> depth) {
  shallow::Config c;
  c.surface = terrain::inclined_plane(0.0);
  c.grid = {x0, x1, y0, y1, 1, 1};
  c.dry_depth = 1e-6;
  c.cfl = 0.5;
  c.smpm.order = order;
  c.smpm.subdomains_x = sub_x;
  c.smpm.subdomains_y = sub_y;
  c.smpm.interfacial_averaging = averaging;
  c.initial_depth = std::move(depth);
  return c;
}

State state_of(const SpectralSolver& s) { return {s.depth(), s.momentum_x(), s.momentum_y()}; }

double min_of(const std::vector<double>& a) { return *std::min_element(a.begin(), a.end()); }

TEST(SmpmInterfacialAveraging, SolverStepAveragesWhereTheJumpExceedsTheThreshold) {
  // A Gaussian bump on a uniform layer over 4 x 4 subdomains at N = 4, plus a 20 % step on the
  // interface x = 0.5 (sampled one-sided), everywhere wet. One step with and without averaging
  // from the same state: the limiter and the dry threshold stay inactive (h >= h_dry), so the
  // averaged run is exactly the rule applied to the other run's filtered state.
  const auto depth = [](double x, double y) {
    const double r2 = (x - 0.4) * (x - 0.4) + (y - 0.55) * (y - 0.55);
    return 0.1 + 0.08 * std::exp(-r2 / (2 * 0.12 * 0.12)) + (x < 0.5 ? 0.02 : 0.0);
  };
  SpectralSolver plain(solver_config(0, 1, 0, 1, 4, 4, 4, false, depth));
  SpectralSolver avg(solver_config(0, 1, 0, 1, 4, 4, 4, true, depth));
  const double dt = plain.stable_time_step();
  ASSERT_EQ(dt, avg.stable_time_step());
  plain.advance(dt);
  avg.advance(dt);
  const Layout l{4, 4, 4, 1e-6};
  ASSERT_GE(min_of(plain.depth()), l.h_dry);
  ASSERT_GE(min_of(avg.depth()), l.h_dry);
  const int copies = expect_rule(l, state_of(plain), state_of(avg));
  std::printf("SMPM averaging, one step (dt %.3e s): %d interface node copies averaged\n", dt,
              copies);
  EXPECT_GE(copies, 2 * 4 * (l.n + 1));   // at least the step's face x = 0.5
  EXPECT_LT(copies, 2 * 24 * (l.n + 1));  // not every interface: the bump is resolved
  // A few more steps: finite, h >= 0, no negative subdomain means.
  for (int step = 0; step < 30; ++step) {
    avg.advance(avg.stable_time_step());
    ASSERT_TRUE(avg.state_is_finite()) << step;
    ASSERT_GE(min_of(avg.depth()), 0.0) << step;
  }
  EXPECT_EQ(avg.negative_mean_count(), 0);
}

TEST(SmpmInterfacialAveraging, DamBreakMassDriftIsReported) {
  // Ritter's dam break as in the validation tests (h0 = 1 m at x < 0, an interface, onto a dry
  // bed; [-10, 10] m in 20 subdomains at N = 8, h_dry = 1e-5 m), 50 steps. Without averaging V is
  // conserved to round-off (section 4.4); with it V drifts (section 4.3). An averaged pair of
  // copies (equal weights w_0 (L_x/2) L_y) changes V by w_0 (L_x/2) L_y (h(r1 - 1) + h(r2 + 1) -
  // h(r1) - h(r2)): zero for a linear profile, at most 2 h0 w_0 (L_x/2) L_y = 2.8e-3 V0 for one
  // full-depth jump. The state is smooth away from the dam and the front, so over 50 steps the
  // drift stays far below one such jump per step (measured: 1.6e-3 V0); 1e-2 V0 is the sanity
  // bound.
  double drift[2] = {0, 0};
  State final_state[2];
  for (const bool averaging : {false, true}) {
    shallow::Config c = solver_config(-10, 10, 0, 0.5, 8, 20, 1, averaging,
                                      [](double x, double) { return x < 0 ? 1.0 : 0.0; });
    c.dry_depth = 1e-5;
    SpectralSolver s(c);
    const double v0 = s.volume();
    for (int step = 0; step < 50; ++step) {
      s.advance(s.stable_time_step());
      ASSERT_TRUE(s.state_is_finite()) << step;
      ASSERT_GE(min_of(s.depth()), 0.0) << step;
      drift[averaging] = std::max(drift[averaging], std::abs(s.volume() - v0) / v0);
    }
    EXPECT_EQ(s.negative_mean_count(), 0);
    final_state[averaging] = state_of(s);
    std::printf(
        "SMPM dam break, averaging %s: t = %.4f s after %ld steps, max relative mass drift "
        "%.3e, final %+.3e\n",
        averaging ? "on " : "off", s.time(), s.step_count(), drift[averaging],
        (s.volume() - v0) / v0);
  }
  EXPECT_LE(drift[0], 1e-12);
  EXPECT_LT(drift[1], 1e-2);
  EXPECT_NE(final_state[0].h, final_state[1].h);  // the averaging did act
}

}  // namespace
