// The regularised earth pressure treated linearly implicitly in the finite-volume solver
// (fv/implicit_pressure.hpp), checked as the SMPM's is (test_smpm_implicit_pressure.cpp):
// - a small velocity mode u = U(t) sin(kappa x) in a closed box against the damped-oscillator
//   theory of the linearised equations (derived): about a layer h0 at rest on a horizontal
//   frictionless bed, k = k_mid + k' div gives dE/dt = -h0 kappa U,
//   dU/dt = k_mid g kappa E - D kappa^2 U, D = g h0 |k'| / 2, so
//   U(t) = U0 e^{-gamma t} (cos(w t) - gamma/w sin(w t)), gamma = D kappa^2 / 2,
//   w = sqrt(k_mid g h0 kappa^2 - gamma^2), at steps far beyond the explicit limit;
// - a large mode (|div| up to 2.4 eps_div) against the explicit k(div) at its viscous step;
// - the coarse flume released with the regularised k: every cell below the release speed
//   bound, volume kept to round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "smpm_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;

constexpr double kH0 = 0.05, kU0 = 1e-3, kLength = 1.0, kEnd = 0.6;
constexpr int kCells = 200;

shallow::Config box(double cfl, double divergence_scale = 1.0) {
  shallow::Config c =
      base_config(terrain::inclined_plane(0.0), 0.0, kLength, 0.0, 0.125, kCells, 1);
  c.internal_friction = rad(40);
  c.bed_friction = 0.0;
  c.dry_depth = 1e-5 * kH0;
  c.cfl = cfl;
  c.limiter = shallow::Limiter::mc;  // smooth extrema stay second order
  c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
  c.earth_pressure.divergence_scale = divergence_scale;  // 1: |div| <= pi U0 = 3e-3 1/s, linear
  c.earth_pressure.implicit = true;
  c.earth_pressure.implicit_tolerance = 1e-8;
  set_depth(c, [](double, double) { return kH0; });
  return c;
}

// U(t) = (2/L) sum u sin(kappa x) dx over the cells.
double mode_amplitude(const shallow::fv::FiniteVolumeSolver& s) {
  const double kappa = M_PI / kLength;
  double sum = 0;
  for (int i = 0; i < s.cells_x(); ++i) {
    sum += s.dx() * s.momentum_x()[i] / s.depth()[i] * std::sin(kappa * s.cell_x(i));
  }
  return 2.0 / kLength * sum;
}

void set_mode(shallow::fv::FiniteVolumeSolver& s, double u0) {
  const double kappa = M_PI / kLength;
  std::vector<double> h = s.depth(), hu(h.size()), hv(h.size(), 0.0);
  for (int i = 0; i < s.cells_x(); ++i) hu[i] = kH0 * u0 * std::sin(kappa * s.cell_x(i));
  s.set_state(h, hu, hv);
}

struct ModeRun {
  double worst, dt, explicit_limit;
};

ModeRun run(double cfl) {
  const shallow::Config c = box(cfl);
  shallow::fv::FiniteVolumeSolver s(c);
  const double kappa = M_PI / kLength;
  set_mode(s, kU0);
  const shallow::EarthPressure& k = s.earth_pressure();
  const double d = 0.5 * c.gravity * kH0 * k.max_divergence_slope();  // D = g h0 |k'(0)| / 2
  const double gamma = 0.5 * d * kappa * kappa;
  const double w = std::sqrt(k.mid() * c.gravity * kH0 * kappa * kappa - gamma * gamma);
  // The explicit limit dt <= dx^2 / (2 D) (shallow/time_step.hpp, one direction).
  ModeRun r{0, s.stable_time_step(), s.dx() * s.dx() / (2 * d)};
  run_to(s, kEnd, [&] {
    const double t = s.time();
    const double exact =
        kU0 * std::exp(-gamma * t) * (std::cos(w * t) - gamma / w * std::sin(w * t));
    r.worst = std::max(r.worst, std::abs(mode_amplitude(s) - exact) / kU0);
  });
  std::printf(
      "FV implicit k(div) mode, C = %.3f: dt %.3e s (explicit limit %.3e s), %ld steps, "
      "gamma %.3f 1/s, w %.3f rad/s, max |U - U_exact| / U0 = %.3e\n",
      cfl, r.dt, r.explicit_limit, s.step_count(), gamma, w, r.worst);
  return r;
}

TEST(FvImplicitPressure, DampedModeFollowsTheLinearTheoryFarBeyondTheExplicitLimit) {
  const ModeRun coarse = run(0.45);
  const ModeRun fine = run(0.225);
  EXPECT_GT(coarse.dt, 50 * coarse.explicit_limit);
  EXPECT_GT(fine.dt, 25 * fine.explicit_limit);
  // Measured 1.2e-3 and 6.0e-4: first order in dt (ratio 2.0 for dt / 2); without the
  // correction the damping is that of k = k_mid (error 0.55).
  EXPECT_LT(coarse.worst, 2.5e-3);
  EXPECT_LT(fine.worst, 1.2e-3);
  EXPECT_GT(coarse.worst / fine.worst, 1.7);
}

// The large mode u0 = 0.6 m/s (eps_div = 0.8 1/s) to 0.1 s: the explicit k(div) at its viscous
// step against the implicit one at a fixed step, max |h u_implicit - h u_explicit| / (h0 u0).
double gap_to_explicit(bool implicit, double dt) {
  constexpr double kLargeU0 = 0.6, kLargeEnd = 0.1;
  shallow::Config c = box(0.45, 0.8);
  c.earth_pressure.implicit = implicit;
  shallow::fv::FiniteVolumeSolver s(c);
  set_mode(s, kLargeU0);
  static std::vector<double> reference;  // the explicit run's h u
  return debris::test::large_mode_gap(s, implicit, dt, kLargeEnd, kH0, kLargeU0, reference, "FV");
}

TEST(FvImplicitPressure, LargeModeConvergesToTheExplicitKBelowItsLimit) {
  shallow::Config explicit_config = box(0.45, 0.8);
  explicit_config.earth_pressure.implicit = false;
  shallow::fv::FiniteVolumeSolver probe(explicit_config);
  set_mode(probe, 0.6);
  const double explicit_dt = probe.stable_time_step();  // the k(div) viscous limit
  gap_to_explicit(false, 0.0);
  const double half = gap_to_explicit(true, 0.5 * explicit_dt);
  const double far = gap_to_explicit(true, 20 * explicit_dt);
  // Measured 1.25e-3 at half the limit, the rest being the two divergences (central velocity
  // differences in the correction, (d(hu) - u dh) / h in the explicit k), and 1.28e-3 at 20
  // times it; without the correction 0.36.
  EXPECT_LT(half, 2e-3);
  EXPECT_LT(far, 2.5e-3);
}

// The flume (section 6) on 243 x 18 cells with the regularised k at eps_div = 0.086 1/s, to
// 1.5 s at the CFL step (the explicit k(div) would need dt ~ 1e-6 s here). Measured: max
// speed 0.90 m/s with either walls; without the correction (k = k_mid) 1.5 and 46 m/s.
TEST(FvImplicitPressure, CoarseFlumeWithRegularisedKStaysWithinTheReleaseSpeedBound) {
  for (shallow::BoundaryType walls :
       {shallow::BoundaryType::slip_wall, shallow::BoundaryType::no_slip_wall}) {
    SCOPED_TRACE(int(walls));
    shallow::Config c = flume_id2_config(1, 1, walls);
    c.grid.cells_x = 243;
    c.grid.cells_y = 18;
    c.cfl = 0.45;
    c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
    c.earth_pressure.divergence_scale = 0.086;
    c.earth_pressure.implicit = true;
    shallow::fv::FiniteVolumeSolver s(c);
    const double bound = release_speed_bound(s, s.earth_pressure().k_max());
    const double v0 = s.volume(), dt0 = s.stable_time_step();
    double worst_mass = 0, max_speed = 0, min_dt = dt0;
    long iterations = 0;
    run_to(s, 1.5, [&] {
      worst_mass = std::max(worst_mass, std::abs(s.volume() - v0) / v0);
      max_speed = std::max(max_speed, diagnostic(s, "max_speed"));
      min_dt = std::min(min_dt, s.stable_time_step());
      iterations += s.pressure_iterations();
    });
    std::printf(
        "FV flume, regularised k, side walls %d: %ld steps to 1.5 s, max speed %.3f m/s (bound "
        "%.3f), dt min %.2e s (first %.2e), mass error %.1e, front %.3f m, centroid %.4f m, "
        "%.1f CG iterations per step\n",
        int(walls), s.step_count(), max_speed, bound, min_dt, dt0, worst_mass,
        diagnostic(s, "front_x"), diagnostic(s, "centroid_x"),
        static_cast<double>(iterations) / static_cast<double>(s.step_count()));
    ASSERT_TRUE(s.state_is_finite());
    EXPECT_LE(max_speed, bound);
    EXPECT_LE(worst_mass, 1e-12);
    EXPECT_GE(*std::min_element(s.depth().begin(), s.depth().end()), 0.0);
    EXPECT_LT(diagnostic(s, "front_x"), 1.08 - 0.02);  // it stops on the runout
    EXPECT_GT(diagnostic(s, "centroid_x"), 0.3);
  }
}

}  // namespace
