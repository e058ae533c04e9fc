// SMPM mass conservation, positivity and thread-count independence
// (physics/depth-integrated.md sections 4.4, 7.4): a cylinder collapsing on a horizontal plane
// and a short run of the coarse flume (section 6), walls slip and no-slip.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "smpm_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;
using shallow::BoundaryType;

shallow::Config cylinder_config(int subdomains, BoundaryType walls,
                                shallow::EarthPressureMode mode) {
  shallow::Config c =
      smpm_config(terrain::inclined_plane(0.0), -0.5, 0.5, -0.5, 0.5, 8, subdomains, subdomains);
  c.internal_friction = rad(40);
  c.bed_friction = rad(25);
  c.earth_pressure.mode = mode;
  c.earth_pressure.divergence_scale = 0.1;
  c.dry_depth = 1e-7;
  c.boundaries = {walls, walls, walls, walls};
  set_depth(c, [](double x, double y) { return x * x + y * y < 0.04 ? 0.05 : 0.0; });
  return c;
}

struct MassRun {
  double worst_mass = 0, min_h = 0;
  long negative_means = 0;
  bool finite = true;
};

MassRun run_checking_mass(shallow::smpm::SpectralSolver& s, double t_end) {
  const double v0 = s.volume();
  MassRun r;
  run_sim_to(s, t_end, [&] {
    r.worst_mass = std::max(r.worst_mass, std::abs(s.volume() - v0) / v0);
    r.min_h = std::min(r.min_h, min_of(s.depth()));
    r.finite = r.finite && s.state_is_finite();
  });
  r.negative_means = s.negative_mean_count();
  return r;
}

void expect_conservative(const MassRun& r) {
  EXPECT_TRUE(r.finite);
  EXPECT_GE(r.min_h, 0.0);         // h >= 0 at every node after every step
  EXPECT_LE(r.worst_mass, 1e-12);  // section 7.4
  EXPECT_EQ(r.negative_means, 0);  // section 4.4: hbar >= 0 under the time-step rule
}

TEST(SmpmMass, CylinderCollapseConservesMassAndStaysPositive) {
  for (int subdomains : {3, 6}) {
    for (BoundaryType walls : {BoundaryType::slip_wall, BoundaryType::no_slip_wall}) {
      SCOPED_TRACE(testing::Message() << subdomains << " subdomains, walls " << int(walls));
      shallow::smpm::SpectralSolver s(
          cylinder_config(subdomains, walls, shallow::EarthPressureMode::active_passive));
      const MassRun r = run_checking_mass(s, 0.3);
      std::printf(
          "SMPM cylinder %s, walls %d: %ld steps, max mass error %.2e, min h %.1e, "
          "front_x %.3f m\n",
          s.summary().c_str(), int(walls), s.step_count(), r.worst_mass, r.min_h,
          diagnostic(s, "front_x"));
      expect_conservative(r);
      EXPECT_GT(diagnostic(s, "front_x"), 0.3);  // it did collapse outward
    }
  }
}

TEST(SmpmMass, CoarseFlumeConservesMassWithSlipAndNoSlipWalls) {
  for (BoundaryType walls : {BoundaryType::slip_wall, BoundaryType::no_slip_wall}) {
    SCOPED_TRACE(int(walls));
    shallow::smpm::SpectralSolver s(flume_id2_config(54, 2, walls));
    const MassRun r = run_checking_mass(s, 0.15);
    std::printf(
        "SMPM flume %s, side walls %d: %ld steps, max mass error %.2e, centroid_x "
        "%.4f m, front_x %.4f m\n",
        s.summary().c_str(), int(walls), s.step_count(), r.worst_mass, diagnostic(s, "centroid_x"),
        diagnostic(s, "front_x"));
    expect_conservative(r);
    EXPECT_GT(diagnostic(s, "centroid_x"), 0.077);  // it slides downslope
  }
}

TEST(SmpmMass, OutflowVolumeBalancesTheMassLost) {
  // A uniform layer sliding off an incline through an outflow end (a slip wall upslope):
  // mass + outflow is conserved.
  shallow::Config c = smpm_config(terrain::inclined_plane(rad(35)), 0, 1, 0, 0.25, 6, 4, 1);
  c.bed_friction = rad(20);
  c.internal_friction = rad(30);
  c.dry_depth = 1e-7;
  c.boundaries.x_max = BoundaryType::outflow;
  set_depth(c, [](double, double) { return 0.02; });
  shallow::smpm::SpectralSolver s(c);
  const double v0 = s.volume();
  run_sim_to(s, 0.3);
  const double out = s.outflow_volume();
  std::printf("SMPM outflow: V0 %.6e, V %.6e, outflow %.6e, balance error %.2e\n", v0, s.volume(),
              out, std::abs(s.volume() + out - v0) / v0);
  EXPECT_GT(out, 0.1 * v0);  // material left
  EXPECT_LE(std::abs(s.volume() + out - v0) / v0, 1e-12);
}

TEST(SmpmMass, LayerWithThinningRearEdgeSlidesOffA35DegreeSlope) {
  // As above, but the layer thins linearly to zero at the upslope wall, so that its rear edge
  // spreads out into near-dry nodes (h just above h_dry): without the near-dry velocity
  // desingularisation u = hu/h grew there until dt collapsed.
  shallow::Config c = smpm_config(terrain::inclined_plane(rad(35)), 0, 1, 0, 0.25, 6, 4, 1);
  c.bed_friction = rad(20);
  c.internal_friction = rad(30);
  c.dry_depth = 1e-7;
  c.boundaries.x_max = BoundaryType::outflow;
  set_depth(c, [](double x, double) { return 0.02 * x; });
  shallow::smpm::SpectralSolver s(c);
  const double v0 = s.volume(), dt0 = s.stable_time_step();
  double min_dt = dt0, max_speed = 0;
  run_sim_to(s, 0.3, [&] {
    ASSERT_TRUE(s.state_is_finite());
    min_dt = std::min(min_dt, s.stable_time_step());
    max_speed = std::max(max_speed, diagnostic(s, "max_speed"));
  });
  const double out = s.outflow_volume();
  std::printf(
      "SMPM thinning layer: %ld steps (first dt %.2e s, min dt %.2e s), max_speed %.3f "
      "m/s, outflow %.3e of V0, balance error %.2e\n",
      s.step_count(), dt0, min_dt, max_speed, out / v0, std::abs(s.volume() + out - v0) / v0);
  // The layer accelerates at g (sin 35 - cos 35 tan 20) = 2.70 m/s^2: u <= 0.81 m/s at 0.3 s.
  // Without the desingularisation: max_speed 8.09 m/s at the rear edge, min dt 0.099 dt0.
  EXPECT_LT(max_speed, 1.0);
  EXPECT_GT(min_dt, 0.5 * dt0);
  EXPECT_GT(out, 0.1 * v0);
  EXPECT_LE(std::abs(s.volume() + out - v0) / v0, 1e-12);
}

// With the regularised k treated implicitly as well (its conjugate gradients sum in order).
void expect_bitwise_identical_for_one_and_two_threads(bool implicit_regularised) {
  const int saved = omp_get_max_threads();
  std::vector<double> h[2], hu[2], hv[2];
  runtime::Diagnostics d[2];
  double dt[2];
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    shallow::Config c =
        cylinder_config(4, BoundaryType::no_slip_wall,
                        implicit_regularised ? shallow::EarthPressureMode::regularised
                                             : shallow::EarthPressureMode::active_passive);
    c.earth_pressure.implicit = implicit_regularised;
    shallow::smpm::SpectralSolver s(c);
    long blended = 0, iterations = 0;
    run_sim_to(s, 0.1, [&] {
      blended += s.subcell_blended_count();
      iterations += s.pressure_iterations();
    });
    EXPECT_GT(blended, 0);  // the subcell blending (on by default) is part of what is compared
    EXPECT_EQ(iterations > 0, implicit_regularised);
    h[t] = s.depth();
    hu[t] = s.momentum_x();
    hv[t] = s.momentum_y();
    d[t] = s.diagnostics();
    dt[t] = s.stable_time_step();
  }
  omp_set_num_threads(saved);
  EXPECT_EQ(h[0], h[1]);
  EXPECT_EQ(hu[0], hu[1]);
  EXPECT_EQ(hv[0], hv[1]);
  EXPECT_EQ(d[0], d[1]);  // diagnostics sum per subdomain, then subdomains in order
  EXPECT_EQ(dt[0], dt[1]);
}

TEST(SmpmThreads, BitwiseIdenticalForOneAndTwoThreads) {
  expect_bitwise_identical_for_one_and_two_threads(false);
}

TEST(SmpmThreads, BitwiseIdenticalForOneAndTwoThreadsWithImplicitRegularisedK) {
  expect_bitwise_identical_for_one_and_two_threads(true);
}

}  // namespace
