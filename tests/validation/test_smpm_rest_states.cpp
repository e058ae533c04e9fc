// SMPM rest states (physics/depth-integrated.md section 7.4 (a)-(d)): u stays exactly 0 for
// every k mode, h is unchanged in the uniform layers, mass is exact.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "smpm_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;
using shallow::EarthPressureMode;

struct RestCase {
  const char* name;
  double slope_deg;
  bool flat;  // uniform layer or Gaussian pile
  double h0;
};

// (a) flat layer, horizontal; (b) uniform layer on 20 deg; (c) pile h0 = 1 cm, horizontal;
// (d) pile h0 = 5 mm on 20 deg. phi_int = 40, delta = 30 deg, walls, N = 8 on 4 x 4, 1 s.
TEST(SmpmRestStates, StayExactlyAtRestForEveryKMode) {
  const RestCase cases[] = {
      {"a", 0, true, 0.05}, {"b", 20, true, 0.05}, {"c", 0, false, 0.01}, {"d", 20, false, 0.005}};
  for (const RestCase& rc : cases) {
    // Mode 3: the regularised k treated implicitly, at the flume's eps_div = 0.086 1/s.
    for (int variant : {0, 1, 2, 3}) {
      const EarthPressureMode mode =
          variant == 3 ? EarthPressureMode::regularised : EarthPressureMode(variant);
      SCOPED_TRACE(testing::Message() << "case " << rc.name << " mode " << variant);
      shallow::Config c =
          smpm_config(terrain::inclined_plane(rad(rc.slope_deg)), -0.5, 0.5, -0.5, 0.5, 8, 4, 4);
      c.internal_friction = rad(40);
      c.bed_friction = rad(30);
      c.dry_depth = 1e-5 * rc.h0;
      c.earth_pressure.mode = mode;
      // eps_div = 2 1/s: the regularised k's viscous time-step limit (at div = 0 everywhere)
      // would otherwise take ~1e5 steps for this 1 s run; the state is the same for any eps.
      c.earth_pressure.divergence_scale = variant == 3 ? 0.086 : 2.0;
      c.earth_pressure.implicit = variant == 3;
      const double sigma = 0.1;
      set_depth(c, [&](double x, double y) {
        return rc.flat ? rc.h0 : rc.h0 * std::exp(-(x * x + y * y) / (2 * sigma * sigma));
      });
      shallow::smpm::SpectralSolver s(c);
      const std::vector<double> h_start = s.depth();
      const double v0 = s.volume();
      double max_m = 0;
      run_sim_to(s, 1.0, [&] {
        max_m = std::max({max_m, max_abs(s.momentum_x()), max_abs(s.momentum_y())});
      });
      double dh = 0;
      for (std::size_t n = 0; n < h_start.size(); ++n) {
        dh = std::max(dh, std::abs(s.depth()[n] - h_start[n]));
      }
      std::printf(
          "SMPM rest %s mode %d: %ld steps, max |m| %.1e, max |h - h0| %.2e m, "
          "max_speed %.1e\n",
          rc.name, variant, s.step_count(), max_m, dh, diagnostic(s, "max_speed"));
      EXPECT_EQ(max_m, 0.0);  // section 7.4: u = 0 exactly
      EXPECT_EQ(diagnostic(s, "max_speed"), 0.0);
      EXPECT_LE(std::abs(s.volume() - v0) / v0, 1e-12);
      if (rc.flat) {
        // D of a constant is exactly 0 (reference subtraction), equal face states give a zero
        // penalty and the filter keeps constants bitwise: h does not change at all.
        EXPECT_EQ(dh, 0.0);
      } else {
        // The filter (p = 12, every step) smooths the under-resolved piles (sigma = 0.1 m on
        // 0.25 m subdomains) while m stays 0 (section 7.4): measured 2 % (c, constant k, 101
        // steps) to 10 % (c, regularised, 1060 steps) of h0 at the pile top.
        EXPECT_LE(dh, 0.15 * rc.h0);
      }
    }
  }
}

}  // namespace
