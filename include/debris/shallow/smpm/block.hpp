#pragma once
// Per-subdomain (N+1) x (N+1) nodal blocks as Eigen types: fixed size for the compiled degrees
// (N + 1 = 9 for the default N = 8), dynamic with fixed-capacity stack storage otherwise, so
// that no kernel allocates. Values are stored with i (x) fastest: Q(i, j), i along x.
#include <Eigen/Core>

namespace debris::shallow::smpm {

inline constexpr int kMaxNodes1D = 17;  // N <= 16

template <int N1>
struct Block {
  static constexpr int max = N1 == Eigen::Dynamic ? kMaxNodes1D : N1;
  // A local block on the stack.
  using Mat = Eigen::Matrix<double, N1, N1, Eigen::ColMajor, max, max>;
  // A block of a solver array (or an operator matrix) in place.
  using Map = Eigen::Map<Eigen::Matrix<double, N1, N1>>;
  using ConstMap = Eigen::Map<const Eigen::Matrix<double, N1, N1>>;
};

// out = D (Q - 1 Q_0.), the derivative along x (the first index) up to the factor 2/L_x: with
// the first row subtracted, data constant along x differentiates to exactly 0 (section 4.1:
// D of a constant is zero), and the m = 0 term vanishes. i runs innermost, contiguous in D, Q
// and out.
template <typename D, typename Q, typename Out>
void derivative_x(const D& d, const Q& q, Out& out) {
  const int n = static_cast<int>(q.rows());
  for (int j = 0; j < n; ++j) {
    double acc[kMaxNodes1D] = {};
    for (int m = 1; m < n; ++m) {
      const double q_m = q(m, j) - q(0, j);
      for (int i = 0; i < n; ++i) acc[i] += d(i, m) * q_m;
    }
    for (int i = 0; i < n; ++i) out(i, j) = acc[i];
  }
}
// out = (Q - Q_.0 1^T) D^T, the same along y (the second index).
template <typename D, typename Q, typename Out>
void derivative_y(const D& d, const Q& q, Out& out) {
  const int n = static_cast<int>(q.rows());
  for (int j = 0; j < n; ++j) {
    double acc[kMaxNodes1D] = {};
    for (int m = 1; m < n; ++m) {
      const double d_jm = d(j, m);
      for (int i = 0; i < n; ++i) acc[i] += (q(i, m) - q(i, 0)) * d_jm;
    }
    for (int i = 0; i < n; ++i) out(i, j) = acc[i];
  }
}

}  // namespace debris::shallow::smpm
