// Long validation: a resolved sphere settling in a viscous fluid at low Reynolds number
// (physics/sph-dem.md section 12.6), terminal velocity against Stokes' law corrected for the box
// walls by running two box sizes. Label `long`. DEBRIS_SETTLING_RESOLUTION=<d/dx> (default 8;
// section 12.6 asks for 16, eight times the particles).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "../sph_helpers.hpp"

namespace {
using namespace debris;
using namespace debris::sph;
using test::run_sph_to;

constexpr double kG = 9.81;

// mu = 4 Pa s, rho_f = 1000, rho_s = 2000 kg/m^3, d = 0.01 m: v_t = (rho_s - rho_f) g d^2/(18 mu)
// = 0.0136 m/s, Re_p = 0.034, tau = (rho_s + rho_f/2) d^2/(18 mu) = 3.5 ms (section 12.6, with
// the viscosity doubled from its example to halve Re_p).
constexpr double kViscosity = 4.0, kFluid = 1000.0, kSolid = 2000.0, kDiameter = 0.01;

struct Settling {
  double terminal;         // mean v_z over the last 2 tau (m/s, downward positive)
  double previous;         // mean v_z over the 2 tau before
  double lattice_volume;   // the fluid lattice's volume inside the sphere (its buoyancy)
  double max_density_dev;  // max |rho/rho_0 - 1| at the end
  long steps;
};

// The sphere released from rest at the centre of a closed cubic box of side d/lambda, filled
// with fluid started hydrostatic, Adami walls on all faces (and DEM planes), c_0 = 10 sqrt(g D),
// alpha = 0, Fourtakas diffusion; run to 8 tau.
Settling settle(double lambda, int resolution) {
  const double dx = kDiameter / resolution, side = kDiameter / lambda;
  const double cells = std::round(side / dx), box = cells * dx;
  Config c;
  c.spacing = dx;
  c.fluid.reference_density = kFluid;
  c.fluid.viscosity = kViscosity;
  c.fluid.sound_speed = 10 * std::sqrt(kG * box);
  c.numerics.alpha = 0;
  c.numerics.density_diffusion = DensityDiffusion::fourtakas;
  c.domain = {{0, 0, 0}, {box, box, box}};
  const TaitEquation eos(kFluid, c.fluid.sound_speed);
  ParticleSet fluid;
  MarkerSet markers;
  std::uint32_t id = 0;
  fill_block(fluid, c.domain, dx, eos, -kG, true, 0, id);
  add_box_walls(markers, c.domain, {true, true, true, true, true, true}, dx, 3);
  const dem::Vec3 centre{0.5 * box, 0.5 * box, 0.5 * box};
  const double radius = 0.5 * kDiameter;
  Settling r{};
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const dem::Vec3 d{fluid.x[i] - centre[0], fluid.y[i] - centre[1], fluid.z[i] - centre[2]};
    if (dem::norm(d) < radius) r.lattice_volume += dx * dx * dx;
  }
  Boulders b;
  b.spheres.add(centre, radius, kSolid);
  for (int a = 0; a < 3; ++a) {
    dem::Vec3 n{0, 0, 0};
    n[a] = 1;
    b.walls.planes.push_back({{0, 0, 0}, n});
    n[a] = -1;
    b.walls.planes.push_back({{box, box, box}, n});
  }
  b.contacts.impact_speed = 0.1;
  b.lattice_point = {0.5 * dx, 0.5 * dx, 0.5 * dx};
  ParticleSolver s(c, std::move(fluid), std::move(markers), std::move(b));
  const double tau = (kSolid + 0.5 * kFluid) * kDiameter * kDiameter / (18 * kViscosity);
  double sum = 0, previous = 0;
  long samples = 0, previous_samples = 0;
  run_sph_to(s, 4 * tau);
  run_sph_to(s, 6 * tau, [&] {
    previous -= s.boulders()->spheres().velocity[0][2];
    ++previous_samples;
  });
  run_sph_to(s, 8 * tau, [&] {
    sum -= s.boulders()->spheres().velocity[0][2];
    ++samples;
  });
  r.terminal = sum / samples;
  r.previous = previous / previous_samples;
  r.max_density_dev = std::max(std::abs(test::sph_diagnostic(s, "max_density_ratio") - 1),
                               std::abs(test::sph_diagnostic(s, "min_density_ratio") - 1));
  r.steps = s.step_count();
  EXPECT_TRUE(s.state_is_finite());
  EXPECT_EQ(s.removed_count(), 0);
  return r;
}

// Terminal velocity of a sphere of the given net weight (N) with Schiller & Naumann's drag,
// C_d = (24/Re)(1 + 0.15 Re^0.687) (section 12.6): 3 pi mu d v (1 + 0.15 Re^0.687) = weight.
double schiller_naumann_terminal(double weight) {
  double v = weight / (3 * std::numbers::pi * kViscosity * kDiameter);
  for (int k = 0; k < 50; ++k) {
    const double re = kFluid * v * kDiameter / kViscosity;
    v = weight / (3 * std::numbers::pi * kViscosity * kDiameter * (1 + 0.15 * std::pow(re, 0.687)));
  }
  return v;
}

// Two boxes, lambda = d/D = 1/6 and 1/8. The walls slow the sphere by a drag factor
// K = 1 + k lambda to first order (Haberman & Sayre's tube has k = 2.105); the two runs give
// k and the unbounded terminal velocity v_inf = v (1 + k lambda), which must match Stokes'
// (with Schiller & Naumann's 1.5% at Re_p = 0.034) within 10% (the tolerance). The
// net weight is rho_s V g - rho_f V_lattice g: the buoyancy is that of the lattice volume the
// sphere displaces (tests/validation/test_sph_dem_coupling.cpp), the mass that of the sphere.
TEST(SphSettlingLong, TerminalVelocityMatchesStokesAfterTheWallCorrection) {
  const char* env = std::getenv("DEBRIS_SETTLING_RESOLUTION");
  const int resolution = env ? std::atoi(env) : 8;
  ASSERT_GE(resolution, 4);
  const double lambdas[2] = {1.0 / 6, 1.0 / 8};
  Settling runs[2];
  for (int k = 0; k < 2; ++k) {
    runs[k] = settle(lambdas[k], resolution);
    std::printf(
        "settling d/dx = %d, lambda = %.4f: terminal %.5f m/s (2 tau earlier %.5f), lattice "
        "volume / sphere %.4f, max |rho/rho_0 - 1| %.2e, steps %ld\n",
        resolution, lambdas[k], runs[k].terminal, runs[k].previous,
        runs[k].lattice_volume / (std::numbers::pi * std::pow(kDiameter, 3) / 6),
        runs[k].max_density_dev, runs[k].steps);
    // Terminal: the last two windows agree within 2% (v(t) relaxes as exp(-t/tau)).
    EXPECT_NEAR(runs[k].terminal, runs[k].previous, 0.02 * runs[k].terminal);
    EXPECT_LT(runs[k].max_density_dev, 0.02);
  }
  // 1/v = (1 + k lambda)/v_inf for both boxes.
  const double a = 1 / runs[0].terminal, b = 1 / runs[1].terminal;
  const double v_inf = (lambdas[0] - lambdas[1]) / (lambdas[0] * b - lambdas[1] * a);
  const double k = (a * v_inf - 1) / lambdas[0];
  const double volume = std::numbers::pi * std::pow(kDiameter, 3) / 6;
  const double stokes =
      schiller_naumann_terminal((kSolid * volume - kFluid * runs[1].lattice_volume) * kG);
  const double ideal = schiller_naumann_terminal((kSolid - kFluid) * volume * kG);
  std::printf(
      "settling: v_inf %.5f m/s (wall coefficient k = %.2f) against Stokes-Schiller-Naumann "
      "%.5f m/s with the lattice's buoyancy (%.5f with the sphere's): %+.2f%%\n",
      v_inf, k, stokes, ideal, 100 * (v_inf / stokes - 1));
  EXPECT_NEAR(v_inf, stokes, 0.10 * stokes);
  EXPECT_GT(k, 0.0);  // the walls slow it
}

}  // namespace
