// The regularised earth pressure treated linearly implicitly in SMPM (implicit_pressure.hpp),
// against the linear theory of a small velocity mode in a closed box (derived): about a layer
// h0 at rest on a horizontal frictionless bed, k = k_mid + k' div gives
//   dE/dt = -h0 kappa U,   dU/dt = k_mid g kappa E - D kappa^2 U,   D = g h0 |k'| / 2
// for u = U(t) sin(kappa x), eta = E(t) cos(kappa x): a damped oscillator, U(0) = U0, E(0) = 0,
//   U(t) = U0 e^{-gamma t} (cos(w t) - gamma/w sin(w t)),  gamma = D kappa^2 / 2,
//   w = sqrt(k_mid g h0 kappa^2 - gamma^2).
// The step is 14 and 28 times the explicit limit of the k(div) viscosity; the implicit scheme
// converges to the theory at first order in dt.
// A large mode (|div| up to 2.4 eps_div, where tanh is far from linear) checks the nonlinear
// consistency: below the explicit limit the implicit run converges to the explicit k(div) run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "debris/shallow/earth_pressure.hpp"
#include "smpm_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::test;

constexpr double kH0 = 0.05, kU0 = 1e-3, kLength = 1.0, kEnd = 0.6;

shallow::Config box(double cfl, double divergence_scale = 1.0) {
  shallow::Config c = smpm_config(terrain::inclined_plane(0.0), 0.0, kLength, 0.0, 0.125, 8, 8, 1);
  c.internal_friction = rad(40);
  c.bed_friction = 0.0;
  c.dry_depth = 1e-5 * kH0;
  c.cfl = cfl;
  c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
  c.earth_pressure.divergence_scale = divergence_scale;  // 1: |div| <= pi U0 = 3e-3 1/s, linear
  c.earth_pressure.implicit = true;
  c.earth_pressure.implicit_tolerance = 1e-8;
  set_depth(c, [](double, double) { return kH0; });
  return c;
}

// U(t) = (2/L) int u sin(kappa x) dx / W by GLL quadrature.
double mode_amplitude(const shallow::smpm::SpectralSolver& s) {
  const double kappa = M_PI / kLength;
  double sum = 0;
  for (long n = 0; n < s.node_count(); ++n) {
    sum += s.node_area()[n] * s.momentum_x()[n] / s.depth()[n] * std::sin(kappa * s.node_x()[n]);
  }
  return 2.0 / kLength * sum / 0.125;
}

struct ModeRun {
  double worst, dt, explicit_limit;
  long steps;
};

// Sets u = u0 sin(kappa x) on the layer.
void set_mode(shallow::smpm::SpectralSolver& s, double u0) {
  const double kappa = M_PI / kLength;
  std::vector<double> h = s.depth(), hu(h.size()), hv(h.size(), 0.0);
  for (std::size_t n = 0; n < h.size(); ++n) hu[n] = kH0 * u0 * std::sin(kappa * s.node_x()[n]);
  s.set_state(h, hu, hv);
}

ModeRun run(double cfl) {
  const shallow::Config c = box(cfl);
  shallow::smpm::SpectralSolver s(c);
  const double kappa = M_PI / kLength;
  set_mode(s, kU0);
  const shallow::EarthPressure& k = s.earth_pressure();
  const double d = 0.5 * c.gravity * kH0 * k.max_divergence_slope();  // D = g h0 |k'(0)| / 2
  const double gamma = 0.5 * d * kappa * kappa;
  const double w = std::sqrt(k.mid() * c.gravity * kH0 * kappa * kappa - gamma * gamma);
  // The explicit limit dt <= dx_min^2 / (2 D) (shallow/time_step.hpp, one direction).
  const double dx_min = s.basis().min_spacing() * 0.5 * kLength / 8;
  ModeRun r{0, s.stable_time_step(), dx_min * dx_min / (2 * d), 0};
  run_sim_to(s, kEnd, [&] {
    const double t = s.time();
    const double exact =
        kU0 * std::exp(-gamma * t) * (std::cos(w * t) - gamma / w * std::sin(w * t));
    r.worst = std::max(r.worst, std::abs(mode_amplitude(s) - exact) / kU0);
  });
  r.steps = s.step_count();
  std::printf(
      "implicit k(div) mode, C = %.3f: dt %.3e s (explicit limit %.3e s), %ld steps, "
      "gamma %.3f 1/s, w %.3f rad/s, max |U - U_exact| / U0 = %.3e\n",
      cfl, r.dt, r.explicit_limit, r.steps, gamma, w, r.worst);
  return r;
}

TEST(SmpmImplicitPressure, DampedModeFollowsTheLinearTheoryFarBeyondTheExplicitLimit) {
  const ModeRun coarse = run(0.5);
  const ModeRun fine = run(0.25);
  EXPECT_GT(coarse.dt, 25 * coarse.explicit_limit);  // 28.5
  EXPECT_GT(fine.dt, 12 * fine.explicit_limit);      // 14.3
  // Measured 8.9e-4 and 4.4e-4: first order in dt (ratio 2 for dt / 2). With the stages
  // carrying the stiff part explicitly (increment form) the mode drowned in 0.2 m/s noise;
  // without the correction the damping is that of k = k_mid (error 0.5).
  EXPECT_LT(coarse.worst, 2e-3);
  EXPECT_LT(fine.worst, 1e-3);
  EXPECT_GT(coarse.worst / fine.worst, 1.7);
}

// The large mode u0 = 0.6 m/s (Froude 0.86, |div| <= 1.9 1/s against eps_div = 0.8 1/s) to
// 0.1 s: the explicit k(div) at its viscous step against the implicit one at a fixed step,
// max |h u_implicit - h u_explicit| / (h0 u0) at the end.
double gap_to_explicit(bool implicit, double dt) {
  constexpr double kLargeU0 = 0.6, kLargeEnd = 0.1;
  shallow::Config c = box(0.45, 0.8);
  c.earth_pressure.implicit = implicit;
  shallow::smpm::SpectralSolver s(c);
  set_mode(s, kLargeU0);
  static std::vector<double> reference;  // the explicit run's h u
  return debris::test::large_mode_gap(s, implicit, dt, kLargeEnd, kH0, kLargeU0, reference, "SMPM");
}

TEST(SmpmImplicitPressure, LargeModeConvergesToTheExplicitKBelowItsLimit) {
  shallow::Config explicit_config = box(0.45, 0.8);
  explicit_config.earth_pressure.implicit = false;
  shallow::smpm::SpectralSolver probe(explicit_config);
  set_mode(probe, 0.6);
  const double explicit_dt = probe.stable_time_step();  // the k(div) viscous limit, 1.5e-5 s
  gap_to_explicit(false, 0.0);
  // Measured 7.6e-4 at half the limit, the rest being the two divergences (central for the
  // correction, strong form in the explicit stages), and 8.4e-4 at 20 times it. With the
  // tangent k'(div^n) in place of the chord (implicit_pressure.hpp) the latter was 3.6e-3 or
  // 8.9e-3 (two nearby solutions as the CG tolerance varied); with the correction left out
  // the gap is 0.13.
  const double half = gap_to_explicit(true, 0.5 * explicit_dt);
  const double far = gap_to_explicit(true, 20 * explicit_dt);
  EXPECT_LT(half, 1e-3);
  EXPECT_LT(far, 1.5e-3);
}

// The release of the flume (section 6) with the regularised k at 36 x 6 subdomains, to 0.1 s
// at the CFL step: where tanh saturates the pressure stays implicit, so k does not chatter
// between k_act and k_pass from node to node and no node outruns the release. Measured: max
// speed 0.81 m/s; with the tangent k'(div^n), which is 0 there, 55 m/s (thin nodes on the
// pile's upper edge) and dt down to a tenth.
TEST(SmpmImplicitPressure, FlumeReleaseStaysWithinTheReleaseSpeedBound) {
  shallow::Config c = flume_id2_config(36, 6, shallow::BoundaryType::slip_wall);
  c.cfl = 0.45;
  c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
  c.earth_pressure.divergence_scale = 0.086;  // section 6
  c.earth_pressure.implicit = true;
  shallow::smpm::SpectralSolver s(c);
  const double bound = release_speed_bound(s, s.earth_pressure().k_max());
  const double dt0 = s.stable_time_step();
  double max_speed = 0, min_dt = dt0;
  run_sim_to(s, 0.1, [&] {
    max_speed = std::max(max_speed, diagnostic(s, "max_speed"));
    min_dt = std::min(min_dt, s.stable_time_step());
  });
  std::printf(
      "flume release, regularised k at 36 x 6: %ld steps to 0.1 s, max speed %.3f m/s "
      "(bound %.3f), dt min %.2e s (first %.2e), centroid %.4f m\n",
      s.step_count(), max_speed, bound, min_dt, dt0, diagnostic(s, "centroid_x"));
  ASSERT_TRUE(s.state_is_finite());
  EXPECT_LE(max_speed, bound);
  EXPECT_GE(min_dt, 0.5 * dt0);
}

}  // namespace
