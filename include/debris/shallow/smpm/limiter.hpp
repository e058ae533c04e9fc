#pragma once
// Mean-preserving positivity limiter of one SMPM subdomain (physics/depth-integrated.md
// section 4.4; Zhang & Shu 2010, Xing, Zhang & Shu 2010).

namespace debris::shallow::smpm {

// GLL mean sum_ij w_ij q_ij / sum_ij w_ij of one subdomain's n values, w_ij = w_i w_j.
double gll_mean(const double* q, const double* weights, int n);

enum class LimiterOutcome { unchanged, limited, round_off_mean, negative_mean };

// If min h < 0: theta = min(1, hbar / (hbar - min h)), q <- qbar + theta (q - qbar) for h, hu, hv
// (section 4.4). The GLL means stay exact to round-off and min h >= 0 afterwards.
// A negative mean cannot be repaired without creating mass; the subdomain is emptied
// (h = hu = hv = 0, so that no negative depth reaches a square root) and the outcome says
// which case it was: round_off_mean if hbar >= -round_off (the cancellation noise of an
// essentially dry subdomain, e.g. -5e-324), else negative_mean (section 4.4: a bug to report).
LimiterOutcome limit_positivity(double* h, double* hu, double* hv, const double* weights, int n,
                                double round_off);

}  // namespace debris::shallow::smpm
