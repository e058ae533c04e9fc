// Spectral (p) and algebraic (h) convergence of the SMPM on a smooth, everywhere-wet problem
// (physics/depth-integrated.md section 4): a standing-wave perturbation
// h = h0 (1 + 0.1 cos(pi x) cos(pi y)) at rest in a unit box with slip walls, horizontal
// frictionless bed, constant k = 1, run to t = 0.1 s (no shock forms), compared with a
// converged reference of high degree. Filter: off (alpha = 0), so that the test measures the
// discretisation itself; one p-ladder is repeated with the weakened filter p = 16.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "smpm_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;

constexpr double kH0 = 0.1, kEnd = 0.1;

shallow::Config wave_config(int order, int subdomains, double filter_strength) {
  shallow::Config c =
      smpm_config(terrain::inclined_plane(0.0), 0, 1, 0, 1, order, subdomains, subdomains);
  c.dry_depth = 1e-5 * kH0;
  c.smpm.filter_order = 16;
  c.smpm.filter_strength = filter_strength;
  set_depth(c, [](double x, double y) {
    return kH0 * (1.0 + 0.1 * std::cos(M_PI * x) * std::cos(M_PI * y));
  });
  return c;
}

// Runs with a fixed dt (the same for every run, far below every run's limit), so that the
// time-discretisation error is common to all runs and cancels against the reference.
std::unique_ptr<shallow::smpm::SpectralSolver> run_wave(int order, int subdomains, double dt,
                                                        double filter_strength) {
  auto s = std::make_unique<shallow::smpm::SpectralSolver>(
      wave_config(order, subdomains, filter_strength));
  EXPECT_LE(dt, s->stable_time_step());
  run_fixed_dt(*s, kEnd, dt);
  EXPECT_TRUE(s->state_is_finite());
  return s;
}

// sqrt(sum area (h - h_ref)^2 / |domain|) / h0 over the run's nodes, h_ref the reference
// polynomial evaluated there.
double error_against(const shallow::smpm::SpectralSolver& s,
                     const shallow::smpm::SpectralSolver& ref) {
  const SmpmSampler sample(ref);
  double sum = 0;
  for (long c = 0; c < s.node_count(); ++c) {
    const double d = s.depth()[c] - sample(ref.depth(), s.node_x()[c], s.node_y()[c]);
    sum += s.node_area()[c] * d * d;
  }
  return std::sqrt(sum) / kH0;
}

std::vector<double> p_ladder(const std::vector<int>& orders, double filter_strength) {
  const double dt = 4e-4;
  const auto ref = run_wave(16, 2, dt, filter_strength);
  std::vector<double> errors;
  for (int n : orders) {
    errors.push_back(error_against(*run_wave(n, 2, dt, filter_strength), *ref));
    std::printf("p-convergence (2 x 2 subdomains, filter %s): N = %2d  error %.3e\n",
                filter_strength > 0 ? "p = 16" : "off", n, errors.back());
  }
  return errors;
}

TEST(SmpmConvergence, ExponentialInTheDegreeAtFixedSubdomains) {
  const std::vector<int> orders = {4, 6, 8, 10};
  const std::vector<double> e = p_ladder(orders, 0.0);
  for (std::size_t k = 1; k < e.size(); ++k) {
    // log-linear decrease: every +2 in N gains at least a factor 10 ...
    EXPECT_LT(e[k], 0.1 * e[k - 1]) << "N = " << orders[k];
  }
  EXPECT_LT(e[2], 1e-2 * e[0]);  // ... and N = 8 is 100 x better than N = 4
  // ... at a rate that does not slow down (exponential, not algebraic): the gain per step in
  // ln(error) stays within a factor 2 of its mean.
  const double mean_rate = std::log(e.front() / e.back()) / (e.size() - 1);
  for (std::size_t k = 1; k < e.size(); ++k) {
    EXPECT_GT(std::log(e[k - 1] / e[k]), 0.5 * mean_rate);
  }
}

TEST(SmpmConvergence, WeakenedFilterKeepsTheSpectralDecrease) {
  const std::vector<double> e = p_ladder({4, 8}, 36.84);
  EXPECT_LT(e[1], 1e-2 * e[0]);
}

TEST(SmpmConvergence, AlgebraicOrderNearNPlusOneInTheSubdomainSize) {
  const int order = 4;
  const double dt = 2.5e-4;
  const auto ref = run_wave(12, 8, dt, 0.0);
  const int counts[] = {2, 4, 8};
  std::vector<double> e;
  for (int m : counts) {
    e.push_back(error_against(*run_wave(order, m, dt, 0.0), *ref));
    std::printf("h-convergence (N = %d): %d x %d subdomains  error %.3e\n", order, m, m, e.back());
  }
  for (std::size_t k = 1; k < e.size(); ++k) {
    const double observed = std::log2(e[k - 1] / e[k]);
    std::printf("h-convergence observed order %d -> %d subdomains: %.2f (N + 1 = %d)\n",
                counts[k - 1], counts[k], observed, order + 1);
    EXPECT_GE(observed, order - 0.5);  // close to N + 1; asserted >= N - 0.5
  }
}

}  // namespace
