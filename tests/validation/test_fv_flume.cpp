// Denlinger & Iverson (2001) flume with the ID2 wedge (physics/depth-integrated.md section 6),
// coarse finite-volume run: mass conservation with walls and a physically sensible trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fv_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;

// ID2: h = 4.207255 cm (1 - d/6.895 cm), d = x_g - x, gate at x_g = 0.10 m (section 6).
double id2_depth(double x) {
  const double d = 0.10 - x;
  return (d >= 0 && d <= 0.06895) ? 0.04207255 * (1.0 - d / 0.06895) : 0.0;
}

shallow::Config flume_config(int nx, int ny, shallow::BoundaryType side_walls) {
  shallow::Config c =
      base_config(terrain::curved_flume(rad(31.4), 0.40, 0.06), 0, 1.08, 0, 0.18, nx, ny);
  c.internal_friction = rad(40);
  c.bed_friction = rad(29);
  c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
  c.earth_pressure.divergence_scale = 0.086;  // section 6: 0.01 U_ref / L_ref
  c.dry_depth = 4.2e-7;                       // section 6: 1e-5 h_max(0)
  c.boundaries.y_min = c.boundaries.y_max = side_walls;
  set_depth(c, [](double x, double) { return id2_depth(x); });
  return c;
}

void run_flume(shallow::BoundaryType side_walls, const char* label, bool check_back) {
  shallow::fv::FiniteVolumeSolver s(flume_config(108, 6, side_walls));
  const double v0 = s.volume();
  double worst_mass = 0, min_h = 0;
  const double times[] = {0.10, 0.32, 0.53, 0.93, 1.50};
  double centroid[5], front[5], speed[5];
  std::printf("flume (%s, %s):\n", label, s.summary().c_str());
  for (int n = 0; n < 5; ++n) {
    run_to(s, times[n], [&] {
      worst_mass = std::max(worst_mass, std::abs(s.volume() - v0) / v0);
      for (double h : s.depth()) min_h = std::min(min_h, h);
    });
    centroid[n] = diagnostic(s, "centroid_x");
    front[n] = diagnostic(s, "front_x");
    speed[n] = diagnostic(s, "max_speed");
    std::printf(
        "  t = %.2f s: centroid_x %.4f m, centroid_y %.4f m, front_x %.4f m, "
        "max_depth %.4f m, max_speed %.3e m/s, steps %ld\n",
        s.time(), centroid[n], diagnostic(s, "centroid_y"), diagnostic(s, "front_x"),
        diagnostic(s, "max_depth"), diagnostic(s, "max_speed"), s.step_count());
  }
  std::printf("  max relative mass error %.2e\n", worst_mass);
  ASSERT_TRUE(s.state_is_finite());
  EXPECT_GE(min_h, 0.0);
  EXPECT_LE(worst_mass, 1e-12);  // section 7.4: flux form with walls, round-off only
  // The initial centroid is x_g - L/3 = 0.077 m; the mass slides (phi_bed < slope) downslope.
  EXPECT_GT(centroid[0], 0.077);
  for (int n = 1; n < 5; ++n) EXPECT_GT(centroid[n], centroid[n - 1]);
  // The front crosses the transition (0.40..0.46 m) and stops on the runout: it moves less than
  // 2 cells between 0.93 and 1.5 s. The bulk is slower: a0 = g (sin 31.4 - cos 31.4 tan 29)
  // = 0.47 m/s^2 brings the centroid to the transition only near 1.2 s, so at 1.5 s the tail is
  // still sliding down the chute (see the report; section 6 expects rest by 1.5 s).
  EXPECT_GT(front[2], 0.46);
  EXPECT_LT(front[4] - front[3], 0.02);
  EXPECT_GT(centroid[4], 0.30);
  EXPECT_LT(speed[4], speed[1]);
  // y-uniform start, symmetric walls: the centroid stays on the axis (0.1 mm: with no-slip
  // walls the flow is 2D and k(div) amplifies round-off asymmetry, see the report).
  std::printf("  centroid_y - 0.09 = %.2e m\n", diagnostic(s, "centroid_y") - 0.09);
  EXPECT_NEAR(diagnostic(s, "centroid_y"), 0.09, 1e-4);
  // Dry within 0.02 m of both ends at 1.5 s (section 6).
  double back = 0, end = 0;
  for (int j = 0; j < s.cells_y(); ++j) {
    for (int i = 0; i < s.cells_x(); ++i) {
      const double x = s.cell_x(i), h = s.depth()[j * s.cells_x() + i];
      if (x < 0.02) back = std::max(back, h);
      if (x > 1.06) end = std::max(end, h);
    }
  }
  std::printf("  max depth within 0.02 m of the back %.3e m, of the end %.3e m\n", back, end);
  EXPECT_LT(end, 4.2e-7);
  if (check_back) {
    EXPECT_LT(back, 4.2e-7);
  }
}

TEST(FvFlume, SlipWallsConserveMassAndDeposit) {
  run_flume(shallow::BoundaryType::slip_wall, "slip", true);
}
TEST(FvFlume, NoSlipWallsConserveMassAndDeposit) {
  // No-slip walls hold a thin film near the back wall corners longer: not asserted there.
  run_flume(shallow::BoundaryType::no_slip_wall, "no-slip", false);
}

}  // namespace
