// The SMPM shock filter (see the header).
#include "debris/shallow/smpm/shock_filter.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "debris/shallow/smpm/filter.hpp"

namespace debris::shallow::smpm {
namespace {
// At most (16+1)^2 values on the stack: the sensor and the filter allocate nothing.
using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 17, 17>;
}  // namespace

double modal_decay_indicator(const Eigen::MatrixXd& projection, const double* values,
                             int first_mode) {
  std::array<double, 17> shells{};
  modal_shell_energies(projection, values, shells.data());
  double upper = 0, total = 0;
  for (Eigen::Index m = 0; m < projection.rows(); ++m) {
    total += shells[m];
    if (m >= first_mode) upper += shells[m];
  }
  if (!(upper > 0) || !(total > 0)) return -std::numeric_limits<double>::infinity();
  return std::log10(upper / total);  // Persson & Peraire 2006, eq. 7
}

double sensor_ramp(double s, double s0, double kappa) {
  if (s <= s0 - kappa) return 0.0;
  if (s >= s0 + kappa) return 1.0;
  return 0.5 * (1.0 + std::sin(0.5 * std::numbers::pi * (s - s0) / kappa));  // eq. 8
}

ShockFilter::ShockFilter(const LglBasis& basis, const ShockFilterConfig& config)
    : order_(basis.order),
      config_(config),
      vandermonde_(legendre_vandermonde(basis)),
      projection_(modal_projection(basis)) {}

double ShockFilter::apply(double* h, double* hu, double* hv) const {
  const double s = modal_decay_indicator(projection_, h, order_ / 2);
  const double ramp = sensor_ramp(s, config_.threshold, config_.width);
  if (ramp <= 0) return 0.0;
  const Eigen::Index n1 = order_ + 1;
  Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, 17, 1> sigma(n1);
  for (int k = 0; k <= order_; ++k) {
    sigma(k) = filter_sigma(k, order_, config_.order, ramp * config_.strength);
  }
  const Small filt = vandermonde_ * sigma.asDiagonal() * projection_;  // B Lambda M (4.3)
  for (double* values : {h, hu, hv}) {
    // Q <- Filt (Q - Q_00) Filt^T + Q_00, as filter_block: a constant stays bitwise constant.
    Eigen::Map<Eigen::MatrixXd> q(values, n1, n1);
    const double reference = q(0, 0);
    const Small deviation = q.array() - reference;
    const Small along_x = filt * deviation;
    q.noalias() = along_x * filt.transpose();
    q.array() += reference;
  }
  return ramp;
}

}  // namespace debris::shallow::smpm
