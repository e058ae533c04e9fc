// LGL nodes, weights and differentiation (physics/depth-integrated.md section 4.1).
#include "debris/shallow/smpm/lgl.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace debris::shallow::smpm {
namespace {

// (P_N(x), P_{N-1}(x)) by the Bonnet recurrence (k+1) P_{k+1} = (2k+1) x P_k - k P_{k-1}.
std::pair<double, double> legendre_pair(int n, double x) {
  double p_prev = 1.0, p = x;
  if (n == 0) return {1.0, 0.0};
  for (int k = 1; k < n; ++k) {
    const double p_next = ((2.0 * k + 1.0) * x * p - k * p_prev) / (k + 1.0);
    p_prev = p;
    p = p_next;
  }
  return {p, p_prev};
}

// Interior LGL nodes are the roots of P_N'; Newton on (1 - x^2) P_N'(x) = N (P_{N-1} - x P_N)
// from Chebyshev–Gauss–Lobatto guesses (von Winckel's lglnodes iteration), then symmetrised.
std::vector<double> lgl_nodes(int n) {
  std::vector<double> x(n + 1);
  for (int j = 0; j <= n; ++j) {
    double xj = -std::cos(M_PI * j / n);
    if (j > 0 && j < n) {
      for (int it = 0; it < 100; ++it) {
        const auto [p, p_prev] = legendre_pair(n, xj);
        // x_new = x - (x P_N - P_{N-1}) / ((N+1) P_N)  (Newton on the Lobatto polynomial)
        const double step = (xj * p - p_prev) / ((n + 1.0) * p);
        xj -= step;
        if (std::abs(step) < 1e-17) break;
      }
    }
    x[j] = xj;
  }
  for (int j = 0; j <= n / 2; ++j) {  // exact symmetry xi_j = -xi_{N-j}, xi_{N/2} = 0
    const double s = 0.5 * (x[n - j] - x[j]);
    x[j] = -s;
    x[n - j] = s;
  }
  x.front() = -1.0;
  x.back() = 1.0;
  if (n % 2 == 0) x[n / 2] = 0.0;
  return x;
}

}  // namespace

double legendre(int n, double x) { return legendre_pair(n, x).first; }

LglBasis lgl_basis(int order) {
  if (order < 1 || order > 64) {
    throw std::invalid_argument("LGL basis: order must lie in 1..64, got " + std::to_string(order));
  }
  const int n = order;
  LglBasis b;
  b.order = n;
  b.nodes = lgl_nodes(n);
  std::vector<double> p(n + 1);
  b.weights.resize(n + 1);
  for (int j = 0; j <= n; ++j) {
    p[j] = legendre(n, b.nodes[j]);
    b.weights[j] = 2.0 / (n * (n + 1.0) * p[j] * p[j]);  // w_j = 2/(N(N+1) P_N(xi_j)^2)
  }
  b.differentiation.setZero(n + 1, n + 1);
  for (int i = 0; i <= n; ++i) {
    double row_sum = 0;
    for (int j = 0; j <= n; ++j) {
      if (i == j) continue;
      // D_ij = P_N(xi_i) / (P_N(xi_j) (xi_i - xi_j)) (section 4.1)
      b.differentiation(i, j) = p[i] / (p[j] * (b.nodes[i] - b.nodes[j]));
      row_sum += b.differentiation(i, j);
    }
    b.differentiation(i, i) = -row_sum;  // negative-sum diagonal: D 1 = 0 (section 4.1)
  }
  return b;
}

Eigen::MatrixXd interpolation_matrix(const std::vector<double>& nodes,
                                     const std::vector<double>& points) {
  const int n = static_cast<int>(nodes.size());
  std::vector<double> lambda(n, 1.0);  // barycentric weights 1 / prod_{k != j} (x_j - x_k)
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < n; ++k) {
      if (k != j) lambda[j] /= nodes[j] - nodes[k];
    }
  }
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(points.size()), n);
  for (std::size_t p = 0; p < points.size(); ++p) {
    const double x = points[p];
    int exact = -1;
    double denominator = 0;
    for (int j = 0; j < n; ++j) {
      if (x == nodes[j])
        exact = j;
      else
        denominator += lambda[j] / (x - nodes[j]);
    }
    if (exact >= 0) {
      m(static_cast<Eigen::Index>(p), exact) = 1.0;
      continue;
    }
    for (int j = 0; j < n; ++j) {  // second barycentric form (Berrut & Trefethen 2004)
      m(static_cast<Eigen::Index>(p), j) = lambda[j] / (x - nodes[j]) / denominator;
    }
  }
  return m;
}

}  // namespace debris::shallow::smpm
