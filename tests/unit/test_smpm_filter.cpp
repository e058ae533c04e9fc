// Exponential modal filter (physics/depth-integrated.md section 4.3).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "debris/shallow/smpm/filter.hpp"

namespace {
using namespace debris::shallow::smpm;

constexpr double kAlpha = 36.84;

TEST(SmpmFilter, SigmaTableAtN8) {
  // Section 4.3, sigma_k for p = 4, 8, 12, 16 at N = 8, k = 0..8 (table precision).
  const int orders[] = {4, 8, 12, 16};
  const double table[4][9] = {
      {1, .991, .866, .483, .100, 3.6e-3, 8.7e-6, 4.2e-10, 1e-16},
      {1, 1, .9994, .986, .866, .424, .025, 3.2e-6, 1e-16},
      {1, 1, 1, .9997, .991, .877, .311, 6.0e-4, 1e-16},
      {1, 1, 1, 1, .9994, .980, .691, .0129, 1e-16},
  };
  for (int r = 0; r < 4; ++r) {
    for (int k = 0; k <= 8; ++k) {
      const double sigma = filter_sigma(k, 8, orders[r], kAlpha);
      // Relative to the tabulated digits: 3 significant digits, 1e-16 entries to 2 %.
      const double tol = table[r][k] < 1e-3 ? 0.06 * table[r][k] : 6e-4;
      EXPECT_NEAR(sigma, table[r][k], tol) << "p = " << orders[r] << " k = " << k;
    }
  }
  EXPECT_EQ(filter_sigma(0, 8, 12, kAlpha), 1.0);  // sigma_0 = 1: the mean is kept
}

TEST(SmpmFilter, ModalProjectionIsTheInverseOfTheVandermonde) {
  for (int n = 2; n <= 16; ++n) {
    const LglBasis b = lgl_basis(n);
    const Eigen::MatrixXd bm = legendre_vandermonde(b) * modal_projection(b);
    EXPECT_LE((bm - Eigen::MatrixXd::Identity(n + 1, n + 1)).cwiseAbs().maxCoeff(), 1e-13)
        << "N = " << n;  // C_NN = N/2 makes M = B^-1 exactly (section 4.3)
  }
}

// Random-looking but reproducible nodal data.
std::vector<double> sample_block(int n1) {
  std::vector<double> q(static_cast<std::size_t>(n1) * n1);
  for (std::size_t c = 0; c < q.size(); ++c) q[c] = 1.0 + 0.5 * std::sin(1.7 * c + 0.3 * c * c);
  return q;
}

double gll_mean_2d(const LglBasis& b, const std::vector<double>& q) {
  const int n1 = b.order + 1;
  double s = 0;
  for (int j = 0; j < n1; ++j) {
    for (int i = 0; i < n1; ++i) s += b.weights[i] * b.weights[j] * q[j * n1 + i];
  }
  return s / 4.0;
}

TEST(SmpmFilter, PreservesTheGllMeanExactly) {
  for (int n : {4, 8, 12, 16}) {
    const LglBasis b = lgl_basis(n);
    for (int p : {4, 12}) {
      const Eigen::MatrixXd filt = filter_matrix(b, p, kAlpha);
      std::vector<double> q = sample_block(n + 1);
      const double before = gll_mean_2d(b, q);
      filter_subdomain(filt, q.data());
      EXPECT_NEAR(gll_mean_2d(b, q), before, 1e-15 * n) << "N = " << n << " p = " << p;
    }
  }
}

TEST(SmpmFilter, KeepsPolynomialsBelowTheCutOffAndConstantsBitwise) {
  const LglBasis b = lgl_basis(8);
  const Eigen::MatrixXd filt = filter_matrix(b, 12, kAlpha);
  const int n1 = 9;
  std::vector<double> constant(n1 * n1, 0.05);
  filter_subdomain(filt, constant.data());
  for (double v : constant) EXPECT_EQ(v, 0.05);
  // A degree-1 field passes nearly unchanged: sigma_1 = exp(-alpha 8^-12) = 1 - 5.4e-10.
  std::vector<double> linear(n1 * n1);
  for (int j = 0; j < n1; ++j) {
    for (int i = 0; i < n1; ++i) linear[j * n1 + i] = 1.0 + b.nodes[i] - 0.5 * b.nodes[j];
  }
  std::vector<double> filtered = linear;
  filter_subdomain(filt, filtered.data());
  for (std::size_t c = 0; c < linear.size(); ++c) EXPECT_NEAR(filtered[c], linear[c], 1e-9);
  // The highest mode is removed: sigma_N = 1e-16.
  std::vector<double> top(n1 * n1);
  for (int j = 0; j < n1; ++j) {
    for (int i = 0; i < n1; ++i) top[j * n1 + i] = legendre(8, b.nodes[i]);
  }
  filter_subdomain(filt, top.data());
  for (double v : top) EXPECT_NEAR(v, 0.0, 1e-13);
}

TEST(SmpmFilter, ZeroStrengthIsTheIdentity) {
  const LglBasis b = lgl_basis(6);
  const Eigen::MatrixXd filt = filter_matrix(b, 12, 0.0);
  EXPECT_LE((filt - Eigen::MatrixXd::Identity(7, 7)).cwiseAbs().maxCoeff(), 1e-13);
}

}  // namespace
