// The SMPM shock filter: sensor (after Persson & Peraire 2006) and the filter where it fires.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "debris/shallow/smpm/filter.hpp"
#include "debris/shallow/smpm/shock_filter.hpp"

namespace {
using namespace debris::shallow;
using namespace debris::shallow::smpm;

// Nodal values f(xi_i, eta_j) of one subdomain at degree N, i fastest.
template <typename F>
std::vector<double> sample(const LglBasis& b, F f) {
  const int n1 = b.order + 1;
  std::vector<double> q(n1 * n1);
  for (int j = 0; j < n1; ++j) {
    for (int i = 0; i < n1; ++i) q[j * n1 + i] = f(b.nodes[i], b.nodes[j]);
  }
  return q;
}

double gll_mean(const LglBasis& b, const std::vector<double>& q) {
  const int n1 = b.order + 1;
  double s = 0;
  for (int j = 0; j < n1; ++j) {
    for (int i = 0; i < n1; ++i) s += b.weights[i] * b.weights[j] * q[j * n1 + i];
  }
  return s / 4;
}

TEST(SmpmShockFilter, IndicatorCountsExactlyTheModesFromK) {
  const LglBasis b = lgl_basis(8);
  const Eigen::MatrixXd m = modal_projection(b);
  // 1 + P_4(xi): energies 4 (P_0, norm 2 x 2) and 2/9 x 2 (P_4 P_0): share (4/9)/(4 + 4/9).
  const auto q = sample(b, [](double x, double) { return 1 + legendre(4, x); });
  const double share = (4.0 / 9) / (4 + 4.0 / 9);
  EXPECT_NEAR(modal_decay_indicator(m, q.data(), 4), std::log10(share), 1e-12);
  // Nothing from degree 5 up, nothing above 0 in a constant: round-off only.
  EXPECT_LT(modal_decay_indicator(m, q.data(), 5), -25);
  const auto c = sample(b, [](double, double) { return 0.3; });
  EXPECT_LT(modal_decay_indicator(m, c.data(), 4), -25);
  const auto zero = sample(b, [](double, double) { return 0.0; });
  EXPECT_EQ(modal_decay_indicator(m, zero.data(), 4), -INFINITY);
}

TEST(SmpmShockFilter, SmoothDepthIsQuietAndAJumpFires) {
  const LglBasis b = lgl_basis(8);
  const Eigen::MatrixXd m = modal_projection(b);
  const ShockFilterConfig defaults;
  // A smooth bump resolved by the subdomain: well below the ramp's foot 10^(s0 - kappa) = 1e-4.
  const auto smooth = sample(b, [](double x, double y) {
    return 0.01 * (1.5 + std::cos(0.5 * x) * std::exp(-0.3 * y * y));
  });
  EXPECT_LT(modal_decay_indicator(m, smooth.data(), 4), defaults.threshold - defaults.width - 1);
  // A depth jump of 1 : 5 inside the subdomain (a stopping front): above 10^(s0 + kappa).
  const auto jump = sample(b, [](double x, double) { return x < 0.1 ? 0.002 : 0.01; });
  EXPECT_GT(modal_decay_indicator(m, jump.data(), 4), defaults.threshold + defaults.width);
}

TEST(SmpmShockFilter, RampIsZeroOneAndHalfAtTheThreshold) {
  EXPECT_EQ(sensor_ramp(-4.0, -3.0, 1.0), 0.0);
  EXPECT_EQ(sensor_ramp(-2.0, -3.0, 1.0), 1.0);
  EXPECT_NEAR(sensor_ramp(-3.0, -3.0, 1.0), 0.5, 1e-15);
  EXPECT_LT(sensor_ramp(-3.5, -3.0, 1.0), sensor_ramp(-3.4, -3.0, 1.0));  // increasing
}

TEST(SmpmShockFilter, LeavesSmoothSubdomainsBitwiseAndKeepsTheMeanWhereItFires) {
  const LglBasis b = lgl_basis(8);
  ShockFilterConfig config;
  config.enabled = true;
  const ShockFilter filter(b, config);
  auto h = sample(b, [](double x, double y) { return 0.02 + 0.005 * x * y; });
  auto hu = sample(b, [](double x, double) { return 0.01 * x; });
  auto hv = hu;
  const auto h0 = h;
  EXPECT_EQ(filter.apply(h.data(), hu.data(), hv.data()), 0.0);
  EXPECT_EQ(h, h0);

  auto jump = sample(b, [](double x, double) { return x < 0.1 ? 0.002 : 0.01; });
  auto m = sample(b, [](double x, double) { return x < 0.1 ? 0.0 : 0.005; });
  auto n = m;
  const double mean_h = gll_mean(b, jump), mean_m = gll_mean(b, m);
  const std::vector<double> before = jump;
  EXPECT_EQ(filter.apply(jump.data(), m.data(), n.data()), 1.0);
  EXPECT_NEAR(gll_mean(b, jump), mean_h, 1e-16);  // sigma_0 = 1: the volume is kept
  EXPECT_NEAR(gll_mean(b, m), mean_m, 1e-16);
  // It smooths: the total variation along x of the filtered row is smaller.
  double tv_before = 0, tv_after = 0;
  for (int i = 0; i < 8; ++i) {
    tv_before += std::abs(before[i + 1] - before[i]);
    tv_after += std::abs(jump[i + 1] - jump[i]);
  }
  EXPECT_LT(tv_after, tv_before);
}

}  // namespace
