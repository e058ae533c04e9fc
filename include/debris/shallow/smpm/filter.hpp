#pragma once
// Exponential modal filter of the SMPM subdomains (physics/depth-integrated.md section 4.3;
// 2D tensor form after Blackburn 2003).
#include <Eigen/Core>

#include "debris/shallow/smpm/block.hpp"
#include "debris/shallow/smpm/lgl.hpp"

namespace debris::shallow::smpm {

// sigma_k = exp(-alpha (k/N)^p) (section 4.3).
double filter_sigma(int k, int order, int p, double alpha);

// B_jk = P_k(xi_j): modal (Legendre) to nodal values.
Eigen::MatrixXd legendre_vandermonde(const LglBasis& basis);
// M = C B^T W, C = diag(1/2, 3/2, .., N-1/2, N/2): nodal to modal, M = B^-1 (section 4.3).
Eigen::MatrixXd modal_projection(const LglBasis& basis);
// Filt = B Lambda M, Lambda = diag(sigma_k) (section 4.3); alpha = 0 gives the identity.
Eigen::MatrixXd filter_matrix(const LglBasis& basis, int p, double alpha);

// Q <- Filt Q Filt^T on one subdomain's (N+1) x (N+1) nodal values (i fastest), in place
// (section 4.3). Filters Q - Q_00 and adds Q_00 back, so a constant stays bitwise constant
// (Filt 1 = 1 holds only to round-off). filt_t = Filt^T. Allocation-free.
template <int N1>
void filter_block(const double* filt, const double* filt_t, int n1, double* values) {
  using B = Block<N1>;
  const typename B::ConstMap f(filt, n1, n1), f_t(filt_t, n1, n1);
  typename B::Map q(values, n1, n1);
  const double reference = q(0, 0);
  typename B::Mat deviation = q.array() - reference;
  typename B::Mat along_x;
  along_x.noalias() = f.lazyProduct(deviation);
  q.noalias() = along_x.lazyProduct(f_t);
  q.array() += reference;
}

// The same for a filter matrix built by filter_matrix (any N; for tests and tools).
void filter_subdomain(const Eigen::MatrixXd& filt, double* values);

// The L2 energy of one subdomain's nodal values (i fastest) per mode shell:
// shells[m] = sum_{max(k,l) = m} q_kl^2 g_k g_l, m = 0..N, with q = M Q M^T the Legendre
// coefficients and g_k = 2/(2k+1) = ||P_k||^2 (the modal analysis of Persson & Peraire 2006,
// AIAA 2006-112, section 3, in tensor form). Allocation-free; `shells` holds N + 1 values.
void modal_shell_energies(const Eigen::MatrixXd& projection, const double* values, double* shells);

}  // namespace debris::shallow::smpm
