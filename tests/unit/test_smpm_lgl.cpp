// LGL nodes, weights, differentiation and interpolation (physics/depth-integrated.md 4.1).
#include <gtest/gtest.h>

#include <cmath>

#include "debris/shallow/smpm/lgl.hpp"

namespace {
using namespace debris::shallow::smpm;

TEST(SmpmLgl, TabulatedNodesAndWeightsAtN8) {
  const LglBasis b = lgl_basis(8);
  // Section 4.1 table (12 digits).
  const double xi[] = {-1, -0.899757995411, -0.677186279511, -0.363117463826, 0};
  const double w[] = {0.027777777778, 0.165495361561, 0.274538712500, 0.346428510973,
                      0.371519274376};
  for (int j = 0; j <= 4; ++j) {
    EXPECT_NEAR(b.nodes[j], xi[j], 5e-13);
    EXPECT_NEAR(b.nodes[8 - j], -xi[j], 5e-13);
    EXPECT_NEAR(b.weights[j], w[j], 5e-13);
    EXPECT_NEAR(b.weights[8 - j], w[j], 5e-13);
  }
  EXPECT_NEAR(b.weights[0], 2.0 / 72.0, 1e-15);         // w_0 = 2/(N(N+1))
  EXPECT_NEAR(b.min_spacing(), 0.100242004589, 5e-13);  // xi_1 - xi_0
  EXPECT_NEAR(b.differentiation(0, 0), -18.0, 1e-12);   // -N(N+1)/4
  EXPECT_NEAR(b.differentiation(8, 8), 18.0, 1e-12);
}

TEST(SmpmLgl, InteriorNodesAreRootsOfTheLegendreDerivative) {
  for (int n = 2; n <= 16; ++n) {
    const LglBasis b = lgl_basis(n);
    for (int j = 1; j < n; ++j) {
      // P_N'(x) = N (x P_N - P_{N-1}) / (x^2 - 1)
      const double x = b.nodes[j];
      const double dp = n * (x * legendre(n, x) - legendre(n - 1, x)) / (x * x - 1.0);
      EXPECT_NEAR(dp, 0.0, 1e-12 * n * n) << "N = " << n << " j = " << j;
      EXPECT_EQ(b.nodes[j], -b.nodes[n - j]);  // exactly symmetric
    }
  }
}

TEST(SmpmLgl, WeightsSumToTwoAndQuadratureIsExactToDegree2NMinus1) {
  for (int n = 2; n <= 16; ++n) {
    const LglBasis b = lgl_basis(n);
    double sum = 0;
    for (double w : b.weights) sum += w;
    EXPECT_NEAR(sum, 2.0, 2e-15 * n) << "N = " << n;
    for (int p = 0; p <= 2 * n - 1; ++p) {
      double q = 0;
      for (int j = 0; j <= n; ++j) q += b.weights[j] * std::pow(b.nodes[j], p);
      const double exact = p % 2 == 1 ? 0.0 : 2.0 / (p + 1);
      EXPECT_NEAR(q, exact, 4e-15 * n) << "N = " << n << " p = " << p;
    }
    // Degree 2N is not integrated exactly (the GLL rule's known defect).
    double q = 0;
    for (int j = 0; j <= n; ++j) q += b.weights[j] * std::pow(b.nodes[j], 2 * n);
    EXPECT_GT(std::abs(q - 2.0 / (2 * n + 1)), 1e-12) << "N = " << n;
  }
}

TEST(SmpmLgl, DifferentiationIsExactOnPolynomialsUpToDegreeN) {
  for (int n = 2; n <= 16; ++n) {
    const LglBasis b = lgl_basis(n);
    // Round-off grows like the norm of D ~ N^2 (D_00 = -N(N+1)/4).
    const double tol = 2e-15 * n * n * n;
    for (int p = 0; p <= n; ++p) {
      for (int i = 0; i <= n; ++i) {
        double d = 0;
        for (int j = 0; j <= n; ++j) d += b.differentiation(i, j) * std::pow(b.nodes[j], p);
        const double exact = p == 0 ? 0.0 : p * std::pow(b.nodes[i], p - 1);
        EXPECT_NEAR(d, exact, tol) << "N = " << n << " p = " << p << " i = " << i;
      }
    }
  }
}

TEST(SmpmLgl, DifferentiationOfAConstantIsZero) {
  for (int n = 2; n <= 16; ++n) {
    const LglBasis b = lgl_basis(n);
    // Rows sum to zero to round-off by construction (negative-sum diagonal); the solver's
    // kernels subtract a reference value first, so a constant gives exactly 0 there.
    for (int i = 0; i <= n; ++i) {
      EXPECT_NEAR(b.differentiation.row(i).sum(), 0.0, 1e-15 * n * n * n) << "N = " << n;
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n + 1);
      EXPECT_EQ((b.differentiation * zero).norm(), 0.0);
    }
  }
}

TEST(SmpmLgl, InterpolationReproducesPolynomials) {
  const LglBasis b = lgl_basis(8);
  const std::vector<double> points = {-1.0, -0.73, 0.0, 0.123, 0.999, 1.0};
  const Eigen::MatrixXd m = interpolation_matrix(b.nodes, points);
  for (std::size_t p = 0; p < points.size(); ++p) {
    double value = 0;
    for (int j = 0; j <= 8; ++j) value += m(p, j) * std::pow(b.nodes[j], 7);
    EXPECT_NEAR(value, std::pow(points[p], 7), 1e-14);
  }
}

TEST(SmpmLgl, RejectsAnOrderOutsideItsRange) {
  EXPECT_THROW(lgl_basis(0), std::invalid_argument);
  EXPECT_THROW(lgl_basis(65), std::invalid_argument);
}

}  // namespace
