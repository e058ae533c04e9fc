// SMPM face penalties, ghost states and the positivity limiter
// (physics/depth-integrated.md sections 4.2, 4.4).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "debris/shallow/smpm/lgl.hpp"
#include "debris/shallow/smpm/limiter.hpp"
#include "debris/shallow/smpm/penalty.hpp"

namespace {
using namespace debris::shallow;
using namespace debris::shallow::smpm;

constexpr double kGz = 9.81, kBeta = 1.0;

NodeState wet(double h, double u, double v, double k = 1.0) {
  return {h, h * u, h * v, u, v, k, kGz};
}

TEST(SmpmPenalty, RusanovIsConsistentAndTheEqualStatePenaltyIsZero) {
  const NodeState q = wet(0.3, 0.7, -0.2, 1.3);
  for (Axis axis : {Axis::x, Axis::y}) {
    for (double n : {-1.0, 1.0}) {
      const Flux f = rusanov_flux(q, q, n, axis, kBeta);
      const Flux own = axis_flux(q, axis, kBeta);
      EXPECT_EQ(f.h, n * own.h);  // F*(q, q) = n F(q), bitwise
      EXPECT_EQ(f.hu, n * own.hu);
      EXPECT_EQ(f.hv, n * own.hv);
      const Flux p = face_penalty(f, own, n, 72.0);
      EXPECT_EQ(p.h, 0.0);
      EXPECT_EQ(p.hu, 0.0);
      EXPECT_EQ(p.hv, 0.0);
    }
  }
}

TEST(SmpmPenalty, RusanovIsConservativeAcrossAFace) {
  const NodeState left = wet(0.4, 1.1, 0.3, 0.8), right = wet(0.1, -0.4, 0.2, 2.1);
  // The east face of the left subdomain and the west face of the right one see opposite fluxes.
  const Flux east = rusanov_flux(left, right, 1.0, Axis::x, kBeta);
  const Flux west = rusanov_flux(right, left, -1.0, Axis::x, kBeta);
  EXPECT_NEAR(east.h + west.h, 0.0, 1e-16);
  EXPECT_NEAR(east.hu + west.hu, 0.0, 1e-16);
  EXPECT_NEAR(east.hv + west.hv, 0.0, 1e-16);
  // Upwind limit: lambda_max = max over both sides of |u| + sqrt(k g_z h).
  const double lambda =
      std::max(1.1 + std::sqrt(0.8 * kGz * 0.4), 0.4 + std::sqrt(2.1 * kGz * 0.1));
  EXPECT_NEAR(east.h, 0.5 * (0.44 - 0.04) - 0.5 * lambda * (0.1 - 0.4), 1e-15);
}

TEST(SmpmPenalty, WallsCarryNoMassAndNoSlipDragsTheTangentialMomentum) {
  const NodeState q = wet(0.2, 0.5, 0.8);
  for (double n : {-1.0, 1.0}) {
    const Flux slip = boundary_flux(q, BoundaryType::slip_wall, n, Axis::x, kBeta);
    const Flux no_slip = boundary_flux(q, BoundaryType::no_slip_wall, n, Axis::x, kBeta);
    EXPECT_EQ(slip.h, 0.0);
    EXPECT_EQ(no_slip.h, 0.0);
    const Flux own = axis_flux(q, Axis::x, kBeta);
    const double lambda = 0.5 + std::sqrt(kGz * 0.2);
    // Slip: the mirrored tangential fluxes cancel, so no tangential stress; no-slip keeps the
    // node's own flux and adds the drag lambda_max h u_t (section 4.2).
    EXPECT_EQ(slip.hv, 0.0);
    EXPECT_NEAR(no_slip.hv - n * own.hv, lambda * 0.2 * 0.8, 1e-14);
    // Normal momentum: n (h u^2 + 1/2 g_z h^2) + lambda h u (q+ - q- = -2 h u).
    EXPECT_NEAR(slip.hu, n * (0.2 * 0.25 + 0.5 * kGz * 0.04) + lambda * 0.2 * 0.5, 1e-14);
  }
  const NodeState g = ghost_state(q, BoundaryType::outflow, Axis::y);
  EXPECT_EQ(g.hv, q.hv);
  const Flux out = boundary_flux(q, BoundaryType::outflow, 1.0, Axis::y, kBeta);
  EXPECT_EQ(out.h, q.h * q.v);  // outflow: F* = n F(q-), no penalty
}

TEST(SmpmLimiter, KeepsTheMeanAndMakesTheDepthNonNegative) {
  const LglBasis b = lgl_basis(8);
  const int n1 = 9, n2 = 81;
  std::vector<double> w(n2), h(n2), hu(n2), hv(n2);
  for (int j = 0; j < n1; ++j) {
    for (int i = 0; i < n1; ++i) {
      const int c = j * n1 + i;
      w[c] = b.weights[i] * b.weights[j];
      h[c] = 0.01 + 0.05 * std::cos(3.0 * b.nodes[i]) * (1 + b.nodes[j]);  // dips below 0
      hu[c] = 0.3 * h[c] + 0.01 * i;
      hv[c] = -0.1 * j;
    }
  }
  ASSERT_LT(*std::min_element(h.begin(), h.end()), 0.0);
  const double mh = gll_mean(h.data(), w.data(), n2), mhu = gll_mean(hu.data(), w.data(), n2),
               mhv = gll_mean(hv.data(), w.data(), n2);
  ASSERT_GT(mh, 0.0);
  EXPECT_EQ(limit_positivity(h.data(), hu.data(), hv.data(), w.data(), n2, 1e-20),
            LimiterOutcome::limited);
  EXPECT_GE(*std::min_element(h.begin(), h.end()), 0.0);
  EXPECT_LE(*std::min_element(h.begin(), h.end()), 1e-10 * mh);  // the minimum lands at ~0
  // Means kept to round-off (a few ulp of the largest value).
  EXPECT_NEAR(gll_mean(h.data(), w.data(), n2), mh, 1e-17);
  EXPECT_NEAR(gll_mean(hu.data(), w.data(), n2), mhu, 1e-16);
  EXPECT_NEAR(gll_mean(hv.data(), w.data(), n2), mhv, 1e-15);
  // A non-negative block is left untouched; a negative mean is reported, not "repaired".
  const std::vector<double> before = h;
  EXPECT_EQ(limit_positivity(h.data(), hu.data(), hv.data(), w.data(), n2, 1e-20),
            LimiterOutcome::unchanged);
  EXPECT_EQ(h, before);
  for (double& x : h) x = -1e-3;
  EXPECT_EQ(limit_positivity(h.data(), hu.data(), hv.data(), w.data(), n2, 1e-20),
            LimiterOutcome::negative_mean);
  EXPECT_EQ(*std::min_element(h.begin(), h.end()), 0.0);  // emptied: no negative depth left
  h.assign(n2, 0.0);
  h[3] = -1e-300;
  EXPECT_EQ(limit_positivity(h.data(), hu.data(), hv.data(), w.data(), n2, 1e-20),
            LimiterOutcome::round_off_mean);
}

}  // namespace
