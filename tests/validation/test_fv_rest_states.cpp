// Rest states, block stopping and lake at rest over a raster bed
// (physics/depth-integrated.md section 7.4; Audusse et al. 2004 for the lake at rest).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "debris/terrain/surface.hpp"
#include "fv_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;
using shallow::EarthPressureMode;

const EarthPressureMode kModes[] = {EarthPressureMode::constant, EarthPressureMode::active_passive,
                                    EarthPressureMode::regularised};

void set_mode(shallow::Config& c, EarthPressureMode mode) {
  c.earth_pressure.mode = mode;
  c.earth_pressure.divergence_scale = 0.05;
}

struct RestCase {
  const char* name;
  double slope_deg;
  bool flat;  // uniform layer (h exact) or Gaussian pile
  double h0;
};

// (a) flat layer, horizontal; (b) uniform layer on 20 deg; (c) pile h0 = 1 cm, horizontal;
// (d) pile h0 = 5 mm on 20 deg. phi_int = 40, delta = 30 deg, walls.
TEST(FvRestStates, StayExactlyAtRestForEveryKMode) {
  const RestCase cases[] = {
      {"a", 0, true, 0.05}, {"b", 20, true, 0.05}, {"c", 0, false, 0.01}, {"d", 20, false, 0.005}};
  for (const RestCase& rc : cases) {
    for (EarthPressureMode mode : kModes) {
      SCOPED_TRACE(testing::Message() << "case " << rc.name << " mode " << int(mode));
      shallow::Config c =
          base_config(terrain::inclined_plane(rad(rc.slope_deg)), -0.5, 0.5, -0.5, 0.5, 40, 40);
      c.internal_friction = rad(40);
      c.bed_friction = rad(30);
      c.dry_depth = 1e-5 * rc.h0;
      set_mode(c, mode);
      const double sigma = 0.1;
      set_depth(c, [&](double x, double y) {
        return rc.flat ? rc.h0 : rc.h0 * std::exp(-(x * x + y * y) / (2 * sigma * sigma));
      });
      shallow::fv::FiniteVolumeSolver s(c);
      const std::vector<double> h_start = s.depth();
      const double v0 = s.volume();
      double max_m = 0;
      run_to(s, 1.0, [&] {
        max_m = std::max({max_m, max_abs(s.momentum_x()), max_abs(s.momentum_y())});
      });
      double dh = 0;
      for (std::size_t n = 0; n < h_start.size(); ++n) {
        dh = std::max(dh, std::abs(s.depth()[n] - h_start[n]));
      }
      std::printf("rest %s mode %d: %ld steps, max |m| %.1e, max |h - h0| %.2e m\n", rc.name,
                  int(mode), s.step_count(), max_m, dh);
      EXPECT_EQ(max_m, 0.0);  // section 7.4: u = 0 exactly
      EXPECT_LE(std::abs(s.volume() - v0) / v0, 1e-12);
      // A state at rest stays exactly as it is: static faces carry no mass flux, so h does not
      // change at all, for the uniform layers and for the friction-held piles alike.
      EXPECT_EQ(dh, 0.0);
    }
  }
}

// Block stopping: a uniform layer pushed with u0 (outflow ends: no pressure gradient).
void block_stopping(double slope_deg, double t_star_expected, double travel_expected) {
  for (EarthPressureMode mode : kModes) {
    SCOPED_TRACE(testing::Message() << "slope " << slope_deg << " mode " << int(mode));
    shallow::Config c = base_config(terrain::inclined_plane(rad(slope_deg)), 0, 1, 0, 0.2, 8, 2);
    c.internal_friction = rad(40);
    c.bed_friction = rad(30);
    c.boundaries.x_min = c.boundaries.x_max = shallow::BoundaryType::outflow;
    set_mode(c, mode);
    set_depth(c, [](double, double) { return 0.05; });
    shallow::fv::FiniteVolumeSolver s(c);
    const double u0 = 1.0;
    s.set_state(s.depth(), std::vector<double>(s.depth().size(), 0.05 * u0),
                std::vector<double>(s.depth().size(), 0.0));
    const double decel =
        9.81 * (std::cos(rad(slope_deg)) * std::tan(rad(30)) - std::sin(rad(slope_deg)));
    const double t_star = u0 / decel;
    EXPECT_NEAR(t_star, t_star_expected, 1e-6);
    double travel = 0, u_prev = u0, worst = 0, dt_max = 0, t_stop = -1;
    while (s.time() < 1.0) {
      const double dt = s.stable_time_step();
      dt_max = std::max(dt_max, dt);
      s.advance(dt);
      const double u = s.momentum_x()[0] / s.depth()[0];
      EXPECT_GE(u, 0.0);                                                // never reverses
      for (double m : s.momentum_x()) EXPECT_EQ(m, s.momentum_x()[0]);  // uniform
      travel += 0.5 * (u_prev + u) * dt;
      if (s.time() < t_star) worst = std::max(worst, std::abs(u - (u0 - decel * s.time())));
      if (u == 0 && t_stop < 0) t_stop = s.time();
      if (s.time() >= t_star + 2 * dt_max) {
        EXPECT_EQ(u, 0.0);
      }
      u_prev = u;
    }
    std::printf(
        "block %g deg mode %d: max |u - u_exact| %.1e before t*, stopped at %.4f s "
        "(t* %.6f), travel %.6f m (exact %.6f)\n",
        slope_deg, int(mode), worst, t_stop, t_star, travel, travel_expected);
    EXPECT_LE(worst, 1e-12);  // SSP-RK2 is exact for constant deceleration: round-off only
    EXPECT_GE(t_stop, t_star);
    EXPECT_LE(t_stop, t_star + 2 * dt_max);             // at most two steps after t*
    EXPECT_NEAR(travel, travel_expected, u0 * dt_max);  // section 7.4: within u0 dt
  }
}

TEST(FvBlockStopping, Slope20) { block_stopping(20, 0.508383, 0.254192); }
TEST(FvBlockStopping, Horizontal) { block_stopping(0, 0.176560, 0.088280); }

// A lake at rest over a smooth raster bump whose top emerges; frictionless, walls.
TEST(FvLakeAtRest, WellBalancedOverAPartlyEmergedBump) {
  terrain::AsciiGrid grid;
  grid.ncols = grid.nrows = 101;
  grid.cellsize = 0.01;
  grid.xllcorner = grid.yllcorner = -0.005;  // centres on 0, 0.01, ..., 1
  grid.values.resize(101 * 101);
  for (int j = 0; j < 101; ++j) {
    for (int i = 0; i < 101; ++i) {
      const double x = 0.01 * i - 0.5, y = 0.01 * j - 0.45;
      grid.values[j * 101 + i] = 0.3 * std::exp(-(x * x + y * y) / (2 * 0.12 * 0.12));
    }
  }
  const double eta0 = 0.2;
  // Not the regularised mode: frictionless, its k(div) acts as an explicit diffusion
  // D = g_z h (k_pass - k_act) / (4 eps_div) far beyond the CFL step's limit, and round-off
  // grows to O(0.1 m^2/s) (see the report). With friction the rest states above hold exactly.
  for (EarthPressureMode mode : {EarthPressureMode::constant, EarthPressureMode::active_passive}) {
    SCOPED_TRACE(int(mode));
    shallow::Config c = base_config(terrain::raster_surface(grid), 0, 1, 0, 1, 40, 40);
    c.internal_friction = rad(35);
    c.bed_friction = 0.0;
    set_mode(c, mode);
    set_depth(c, [&](double x, double y) { return std::max(0.0, eta0 - grid.sample(x, y)); });
    shallow::fv::FiniteVolumeSolver s(c);
    const double v0 = s.volume();
    int dry = 0;
    for (double h : s.depth()) dry += h == 0;
    ASSERT_GT(dry, 0);  // the bump emerges
    run_to(s, 0.5);
    double m = std::max(max_abs(s.momentum_x()), max_abs(s.momentum_y())), deta = 0;
    for (int j = 0; j < s.cells_y(); ++j) {
      for (int i = 0; i < s.cells_x(); ++i) {
        const double h = s.depth()[j * s.cells_x() + i];
        const double b = grid.sample(s.cell_x(i), s.cell_y(j));
        if (h > 0) deta = std::max(deta, std::abs(h + b - eta0));
      }
    }
    std::printf(
        "lake at rest mode %d: %ld steps, %d dry cells, max |hu| %.1e m^2/s, "
        "max |eta - eta0| %.1e m\n",
        int(mode), s.step_count(), dry, m, deta);
    // Round-off accumulated over ~300 steps; an unbalanced bed source gives ~1e-3.
    EXPECT_LE(m, 1e-12);
    EXPECT_LE(deta, 1e-12);
    EXPECT_LE(std::abs(s.volume() - v0) / v0, 1e-12);
  }
}

}  // namespace
