// The SMPM on the coarse Denlinger & Iverson flume (physics/depth-integrated.md section 6) run
// to t = 1.5 s: the mass stops on the runout behind a front that the degree-8 polynomials
// cannot resolve. With the subcell blending (the default) or, without it, the shock filter,
// every node stays below the release speed bound, dt stays near its start, volume is kept to
// round-off and depth stays >= 0.
// Measured with neither (27 x 2 subdomains): slip walls, node speeds up to 54.5 m/s (bound
// 3.3 m/s) and dt down to 1.8e-5 s from 1.2e-3 s; no-slip walls, the state blows up
// (non-finite) before 1.5 s. At 54 x 9, slip: up to 36 m/s and dt 1.3e-5 s after 0.9 s.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "smpm_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;
using shallow::BoundaryType;

// Runs the coarse flume with one of the two remedies and checks the stopping front.
void run_coarse_flume(BoundaryType walls, bool shock_filter, bool regularised = false) {
  SCOPED_TRACE(int(walls));
  shallow::Config c = flume_id2_config(27, 2, walls);
  c.smpm.shock_filter.enabled = shock_filter;
  c.smpm.subcell.enabled = !shock_filter;
  if (regularised) {
    c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
    c.earth_pressure.divergence_scale = 0.086;  // section 6
    c.earth_pressure.implicit = true;
  }
  shallow::smpm::SpectralSolver s(c);
  const double bound = release_speed_bound(s, s.earth_pressure().k_max());
  const double v0 = s.volume(), dt0 = s.stable_time_step();
  double worst_mass = 0, min_h = 0, max_speed = 0, min_dt = dt0;
  long acted = 0, iterations = 0;
  while (s.time() < 1.5) {
    const double dt = s.stable_time_step();
    min_dt = std::min(min_dt, dt);
    s.advance(dt);
    worst_mass = std::max(worst_mass, std::abs(s.volume() - v0) / v0);
    min_h = std::min(min_h, min_of(s.depth()));
    max_speed = std::max(max_speed, diagnostic(s, "max_speed"));
    acted += shock_filter ? s.shock_filtered_count() : s.subcell_blended_count();
    iterations += s.pressure_iterations();
  }
  std::printf(
      "SMPM flume %s, side walls %d, %s%s: %ld steps to %.3f s, max speed %.3f m/s "
      "(bound %.3f), dt min %.2e s (first %.2e), %ld subdomain-steps acted on, mass error "
      "%.1e, front %.3f m, centroid %.4f m, %.1f CG iterations per step\n",
      s.summary().c_str(), int(walls), shock_filter ? "shock filter" : "subcell blending",
      regularised ? ", implicit regularised k" : "", s.step_count(), s.time(), max_speed, bound,
      min_dt, dt0, acted, worst_mass, diagnostic(s, "front_x"), diagnostic(s, "centroid_x"),
      static_cast<double>(iterations) / static_cast<double>(s.step_count()));
  ASSERT_TRUE(s.state_is_finite());
  EXPECT_LE(max_speed, bound);   // energy: no node outruns the release
  EXPECT_GE(min_dt, 0.5 * dt0);  // no collapse of the step (with neither: 0.016 dt0)
  EXPECT_GT(acted, 0);           // the remedy did act
  EXPECT_LE(worst_mass, 1e-12);  // section 7.4: both keep every subdomain's volume
  EXPECT_GE(min_h, 0.0);
  EXPECT_EQ(s.negative_mean_count(), 0);
  // Section 6: the mass stops on the runout, h < h_dry within 0.02 m of the far end.
  EXPECT_LT(diagnostic(s, "front_x"), 1.08 - 0.02);
  EXPECT_GT(diagnostic(s, "centroid_x"), 0.3);  // it left the chute's upper part
}

TEST(SmpmShockFilter, CoarseFlumeStopsWithinTheReleaseSpeedBound) {
  for (BoundaryType walls : {BoundaryType::slip_wall, BoundaryType::no_slip_wall}) {
    run_coarse_flume(walls, true);
  }
}

TEST(SmpmSubcell, CoarseFlumeStopsWithinTheReleaseSpeedBound) {
  for (BoundaryType walls : {BoundaryType::slip_wall, BoundaryType::no_slip_wall}) {
    run_coarse_flume(walls, false);
  }
}

// The regularised k at the flume's eps_div, implicit: the explicit k(div) viscosity would limit
// dt to ~3e-7 s here (1e-4 s with the implicit correction).
TEST(SmpmImplicitPressure, CoarseFlumeWithRegularisedKStopsWithinTheReleaseSpeedBound) {
  run_coarse_flume(BoundaryType::slip_wall, false, true);  // no-slip: in the long tests
}

}  // namespace
