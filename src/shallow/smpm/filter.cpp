// Exponential modal filter (physics/depth-integrated.md section 4.3).
#include "debris/shallow/smpm/filter.hpp"

#include <algorithm>
#include <cmath>

namespace debris::shallow::smpm {

double filter_sigma(int k, int order, int p, double alpha) {
  return std::exp(-alpha * std::pow(static_cast<double>(k) / order, p));  // section 4.3
}

Eigen::MatrixXd legendre_vandermonde(const LglBasis& basis) {
  const int n1 = basis.order + 1;
  Eigen::MatrixXd b(n1, n1);
  for (int j = 0; j < n1; ++j) {
    for (int k = 0; k < n1; ++k) b(j, k) = legendre(k, basis.nodes[j]);  // B_jk = P_k(xi_j)
  }
  return b;
}

Eigen::MatrixXd modal_projection(const LglBasis& basis) {
  const int n = basis.order;
  Eigen::VectorXd c(n + 1);
  for (int k = 0; k < n; ++k) c(k) = k + 0.5;
  c(n) = 0.5 * n;  // C_NN = N/2: the GLL norm of P_N is 2/N (section 4.3)
  const Eigen::Map<const Eigen::VectorXd> w(basis.weights.data(), n + 1);
  return c.asDiagonal() * legendre_vandermonde(basis).transpose() * w.asDiagonal();
}

Eigen::MatrixXd filter_matrix(const LglBasis& basis, int p, double alpha) {
  const int n = basis.order;
  Eigen::VectorXd sigma(n + 1);
  for (int k = 0; k <= n; ++k) sigma(k) = filter_sigma(k, n, p, alpha);
  return legendre_vandermonde(basis) * sigma.asDiagonal() * modal_projection(basis);
}

void filter_subdomain(const Eigen::MatrixXd& filt, double* values) {
  const Eigen::MatrixXd filt_t = filt.transpose();
  filter_block<Eigen::Dynamic>(filt.data(), filt_t.data(), static_cast<int>(filt.rows()), values);
}

void modal_shell_energies(const Eigen::MatrixXd& projection, const double* values, double* shells) {
  // At most (16+1)^2 values on the stack.
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 17, 17>;
  const Eigen::Index n1 = projection.rows();
  const Eigen::Map<const Eigen::MatrixXd> q(values, n1, n1);
  const Small along_x = projection * q;
  const Small modes = along_x * projection.transpose();  // q_kl = (M Q M^T)_kl
  for (Eigen::Index m = 0; m < n1; ++m) shells[m] = 0.0;
  for (Eigen::Index l = 0; l < n1; ++l) {
    for (Eigen::Index k = 0; k < n1; ++k) {
      // ||P_k P_l||^2 = (2/(2k+1)) (2/(2l+1))
      shells[std::max(k, l)] +=
          modes(k, l) * modes(k, l) * (2.0 / (2 * k + 1)) * (2.0 / (2 * l + 1));
    }
  }
}

}  // namespace debris::shallow::smpm
