#pragma once
// The SMPM shock filter: a troubled-subdomain sensor (after Persson & Peraire 2006, AIAA
// 2006-112, section 3) and a strong exponential filter applied only where it fires.
#include <Eigen/Core>

#include "debris/shallow/config.hpp"
#include "debris/shallow/smpm/lgl.hpp"

namespace debris::shallow::smpm {

// s = log10( sum_{max(k,l) >= K} q_kl^2 g_k g_l / sum_{k,l} q_kl^2 g_k g_l ), the share of the
// modes from degree K up in the L2 norm of one subdomain's nodal values (i fastest), with
// q = M Q M^T the Legendre coefficients and g_k = 2/(2k+1) (after Persson & Peraire 2006,
// eq. 7, who take K = N); round-off (~1e-30) where only lower modes are present, -inf for 0.
double modal_decay_indicator(const Eigen::MatrixXd& projection, const double* values,
                             int first_mode);

// The sensor's ramp: 0 for s <= s0 - kappa, 1 for s >= s0 + kappa,
// (1 + sin(pi (s - s0) / (2 kappa))) / 2 between (Persson & Peraire 2006, eq. 8).
double sensor_ramp(double s, double s0, double kappa);

// Per subdomain: s from the depth with K = N/2 (the regular filter empties the top modes
// every step, so an under-resolved front shows in the middle ones), then, where the ramp r is
// positive, h, hu and hv are filtered with sigma_k = exp(-r alpha_s (k/N)^p_s). sigma_0 = 1:
// the subdomain mean, hence the volume, is kept.
class ShockFilter {
 public:
  ShockFilter(const LglBasis& basis, const ShockFilterConfig& config);
  // Filters one subdomain's three (N+1)^2 arrays in place; returns the ramp r (0: untouched).
  double apply(double* h, double* hu, double* hv) const;

 private:
  int order_;
  ShockFilterConfig config_;
  Eigen::MatrixXd vandermonde_, projection_;
};

}  // namespace debris::shallow::smpm
