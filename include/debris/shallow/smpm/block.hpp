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

// out = Q - 1 Q_0. (the first row subtracted from every row): D (Q - 1 Q_0.) = D Q for any Q,
// and it is exactly 0 for data constant along x (section 4.1: D of a constant is zero).
template <typename Out, typename Q>
void minus_first_row(const Q& q, Out& out) {
  out = q.rowwise() - q.row(0);
}
// out = Q - Q_.0 1^T, the same along y.
template <typename Out, typename Q>
void minus_first_col(const Q& q, Out& out) {
  out = q.colwise() - q.col(0);
}

}  // namespace debris::shallow::smpm
