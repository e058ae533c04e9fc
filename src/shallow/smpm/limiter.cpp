// Mean-preserving positivity limiter (physics/depth-integrated.md section 4.4).
#include "debris/shallow/smpm/limiter.hpp"

#include <algorithm>

namespace debris::shallow::smpm {
namespace {

// q <- qbar + theta (q - qbar) (Zhang & Shu 2010).
void contract(double* q, double mean, double theta, int n) {
  for (int i = 0; i < n; ++i) q[i] = mean + theta * (q[i] - mean);
}

}  // namespace

double gll_mean(const double* q, const double* weights, int n) {
  double sum = 0, weight = 0;
  for (int i = 0; i < n; ++i) {
    sum += weights[i] * q[i];
    weight += weights[i];
  }
  return sum / weight;
}

LimiterOutcome limit_positivity(double* h, double* hu, double* hv, const double* weights, int n,
                                double round_off) {
  const double h_min = *std::min_element(h, h + n);
  if (h_min >= 0) return LimiterOutcome::unchanged;
  const double h_mean = gll_mean(h, weights, n);
  if (!(h_mean >= 0)) {
    std::fill(h, h + n, 0.0);
    std::fill(hu, hu + n, 0.0);
    std::fill(hv, hv + n, 0.0);
    return h_mean >= -round_off ? LimiterOutcome::round_off_mean : LimiterOutcome::negative_mean;
  }
  // theta = min(1, hbar/(hbar - min h)) (section 4.4), shrunk by 1e-12 relative so that the
  // contracted minimum lands on a tiny non-negative value despite round-off.
  const double theta = std::min(1.0, h_mean / (h_mean - h_min)) * (1.0 - 1e-12);
  const double hu_mean = gll_mean(hu, weights, n), hv_mean = gll_mean(hv, weights, n);
  contract(h, h_mean, theta, n);
  contract(hu, hu_mean, theta, n);
  contract(hv, hv_mean, theta, n);
  // Round-off guard only (|h| <= 1e-16 hbar here): the contraction keeps the mean, this adds
  // at most that much volume.
  for (int i = 0; i < n; ++i) h[i] = std::max(h[i], 0.0);
  return LimiterOutcome::limited;
}

}  // namespace debris::shallow::smpm
