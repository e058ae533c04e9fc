// Savage–Hutter parabolic cap on an incline with the SMPM solver against its closed form
// (physics/depth-integrated.md section 7.2): 1D (Sub_y = 1, slip side walls), N = 8.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "smpm_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;

struct Moments {
  double centre = 0, half_length = 0, max_depth = 0;
};

// x_c = int x h / int h, L = sqrt(5 var) (section 7.2), h_max over the nodes.
Moments moments(const shallow::smpm::SpectralSolver& s) {
  double m0 = 0, m1 = 0, m2 = 0, h_max = 0;
  for (long c = 0; c < s.node_count(); ++c) {
    const double w = s.node_area()[c] * s.depth()[c], x = s.node_x()[c];
    m0 += w;
    m1 += w * x;
    h_max = std::max(h_max, s.depth()[c]);
  }
  const double xc = m1 / m0;
  for (long c = 0; c < s.node_count(); ++c) {
    const double d = s.node_x()[c] - xc;
    m2 += s.node_area()[c] * s.depth()[c] * d * d;
  }
  return {xc, std::sqrt(5.0 * m2 / m0), h_max};
}

TEST(SmpmParabolicCap, CentreHalfLengthAndDepthMatchTheClosedForm) {
  // zeta = 35, phi_int = 40, phi_bed = 30 deg, k = k_act = 0.818461 (the cap only extends).
  const shallow::Config c = smpm_parabolic_cap(58);
  shallow::smpm::SpectralSolver s(c);
  const double v0 = s.volume();
  EXPECT_NEAR(v0 / kCapWidth, 4.0 / 3.0 * kCapH0 * kCapL0, 1e-12);  // mass/width 4/3 h0 L0
  struct Expected {
    double s, t, dx, h_max;
  };
  // Section 7.2 table: s = L/L0, t(s), x_c - x_c0, h_max.
  const Expected table[] = {{1.5, 1.329223, 0.872168, 0.033333},
                            {2.0, kCapTime2, kCapCentre2, kCapDepth2}};
  double min_h = 0;
  for (const Expected& e : table) {
    run_sim_to(s, e.t, [&] { min_h = std::min(min_h, min_of(s.depth())); });
    const Moments m = moments(s);
    const double err_x = std::abs(m.centre - e.dx) / e.dx;
    const double err_l = std::abs(m.half_length - e.s * kCapL0) / (e.s * kCapL0);
    const double err_h = std::abs(m.max_depth - e.h_max) / e.h_max;
    std::printf(
        "SMPM cap s = %.1f (t = %.6f s, %ld steps): x_c %.6f (exact %.6f, rel err %.2e), "
        "L %.6f (exact %.6f, %.2e), h_max %.6f (exact %.6f, %.2e)\n",
        e.s, s.time(), s.step_count(), m.centre, e.dx, err_x, m.half_length, e.s * kCapL0, err_l,
        m.max_depth, e.h_max, err_h);
    EXPECT_LE(err_x, 0.005);  // section 7.2: 0.5 % (the brief asks 1 %; measured <= 1.4e-4)
    EXPECT_LE(err_l, 0.005);  // measured <= 7.7e-4
    EXPECT_LE(err_h, 0.005);  // measured <= 1e-5
  }
  EXPECT_GE(min_h, 0.0);
  EXPECT_TRUE(s.state_is_finite());
  EXPECT_LE(std::abs(s.volume() - v0) / v0, 1e-12);  // mass exact
}

}  // namespace
