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

namespace {

template <int N1>
void shell_energies(const double* projection, int n1, const double* values, double* shells) {
  using B = Block<N1>;
  const typename B::ConstMap m(projection, n1, n1), q(values, n1, n1);
  typename B::Mat along_x(n1, n1), modes(n1, n1);
  along_x.noalias() = m.lazyProduct(q);
  modes.noalias() = along_x.lazyProduct(m.transpose());  // q_kl = (M Q M^T)_kl
  for (int k = 0; k < n1; ++k) shells[k] = 0.0;
  for (int l = 0; l < n1; ++l) {
    for (int k = 0; k < n1; ++k) {
      // ||P_k P_l||^2 = (2/(2k+1)) (2/(2l+1))
      shells[std::max(k, l)] +=
          modes(k, l) * modes(k, l) * (2.0 / (2 * k + 1)) * (2.0 / (2 * l + 1));
    }
  }
}

}  // namespace

void modal_shell_energies(const Eigen::MatrixXd& projection, const double* values, double* shells) {
  const int n1 = static_cast<int>(projection.rows());
  if (n1 == 9) {
    shell_energies<9>(projection.data(), n1, values, shells);
  } else {
    shell_energies<Eigen::Dynamic>(projection.data(), n1, values, shells);
  }
}

}  // namespace debris::shallow::smpm
