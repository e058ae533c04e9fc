// HLLC flux with dry-bed speeds (physics/depth-integrated.md section 5).
#include <gtest/gtest.h>

#include <cmath>

#include "debris/shallow/fv/hllc.hpp"

namespace {
using namespace debris::shallow;
using namespace debris::shallow::fv;

// Flux values are O(1); 1e-13 allows a few ulps of cancellation in the HLL average.
constexpr double kTol = 1e-13;

void expect_flux_near(const Flux& a, const Flux& b, double tol = kTol) {
  EXPECT_NEAR(a.h, b.h, tol);
  EXPECT_NEAR(a.hu, b.hu, tol);
  EXPECT_NEAR(a.hv, b.hv, tol);
}

TEST(Hllc, ConsistencyForWetStates) {
  for (double beta : {1.0, 1.2, 1.25, 4.0 / 3.0}) {
    for (double u : {-3.0, -0.4, 0.0, 0.4, 3.0}) {
      SCOPED_TRACE(testing::Message() << "beta " << beta << " u " << u);
      const FaceParams p{8.5, beta, 1e-6};
      const FaceState q{0.3, u, -0.7, 0.8};
      expect_flux_near(hllc_flux_x(q, q, p), flux_x(q.h, q.u, q.v, beta, q.k, p.g_z));
      expect_flux_near(hllc_flux_y(q, q, p), flux_y(q.h, q.u, q.v, beta, q.k, p.g_z));
      expect_flux_near(hll_flux_x(q, q, p), flux_x(q.h, q.u, q.v, beta, q.k, p.g_z));
    }
  }
}

TEST(Hllc, MirrorSymmetry) {
  const FaceParams p{9.81, 1.25, 1e-6};
  const FaceState l{0.5, 0.3, 0.2, 0.9}, r{0.2, -0.6, -0.4, 2.1};
  // x -> -x: swap sides, negate u; the mass and y-momentum fluxes change sign.
  const Flux f = hllc_flux_x(l, r, p);
  const Flux m = hllc_flux_x({r.h, -r.u, r.v, r.k}, {l.h, -l.u, l.v, l.k}, p);
  EXPECT_NEAR(m.h, -f.h, kTol);
  EXPECT_NEAR(m.hu, f.hu, kTol);
  EXPECT_NEAR(m.hv, -f.hv, kTol);
  // y -> -y: negate v; only the y-momentum flux changes sign.
  const Flux n = hllc_flux_x({l.h, l.u, -l.v, l.k}, {r.h, r.u, -r.v, r.k}, p);
  EXPECT_NEAR(n.h, f.h, kTol);
  EXPECT_NEAR(n.hu, f.hu, kTol);
  EXPECT_NEAR(n.hv, -f.hv, kTol);
  // The y flux is the x flux of the swapped problem.
  const Flux g = hllc_flux_y({l.h, l.v, l.u, l.k}, {r.h, r.v, r.u, r.k}, p);
  EXPECT_EQ(g.h, f.h);
  EXPECT_EQ(g.hu, f.hv);
  EXPECT_EQ(g.hv, f.hu);
}

TEST(Hllc, MirroredWallStateCarriesNoMass) {
  const FaceParams p{9.81, 1.2, 1e-6};
  // Wall on the left of the cell: the ghost is the inner state with u reflected.
  for (double u : {-0.7, 0.7}) {
    const FaceState in{0.4, u, 0.3, 1.3};
    const Flux f = hllc_flux_x({in.h, -in.u, in.v, in.k}, in, p);
    EXPECT_EQ(f.h, 0.0);
    EXPECT_EQ(f.hv, 0.0);
    // Flow into the wall (u < 0) raises the wall pressure, flow away from it lowers it.
    const double at_rest = pressure(in.k, p.g_z, in.h);
    EXPECT_TRUE(u < 0 ? f.hu > at_rest : f.hu < at_rest) << u;
  }
}

TEST(Hllc, DryBed) {
  const FaceParams p{9.81, 1.0, 1e-6};
  const FaceState dry{0.0, 0.0, 0.0, 1.0}, thin{5e-7, 3.0, 1.0, 1.0};
  const Flux zero = hllc_flux_x(dry, thin, p);  // both below h_dry
  EXPECT_EQ(zero.h, 0.0);
  EXPECT_EQ(zero.hu, 0.0);
  EXPECT_EQ(zero.hv, 0.0);
  // Wet at rest against dry: no mass flux until the pressure has set it moving.
  const FaceState wet{1.0, 0.0, 0.0, 1.0};
  const Flux rest = hllc_flux_x(wet, dry, p);
  EXPECT_EQ(rest.h, 0.0);
  EXPECT_GT(rest.hu, 0.0);
  // Moving wet against dry: S_L = u - c, S_R = u + 2 c, so F_h = h (u + 2 c) / 3.
  const FaceState moving{1.0, 0.5, 0.0, 1.0};
  const Flux f = hllc_flux_x(moving, dry, p);
  const double c = std::sqrt(p.g_z);
  EXPECT_NEAR(f.h, (0.5 + 2.0 * c) / 3.0, 1e-14);
  EXPECT_GT(f.hu, 0.0);
  // Mirror image: dry left of the mirrored state.
  const Flux g = hllc_flux_x(dry, FaceState{1.0, -0.5, 0.0, 1.0}, p);
  EXPECT_NEAR(g.h, -f.h, 1e-14);
  EXPECT_NEAR(g.hu, f.hu, 1e-14);
  // Supersonic flow into a dry bed is pure upwind F_L.
  const FaceState fast{0.1, 5.0, 0.2, 1.0};
  const Flux up = hllc_flux_x(fast, dry, p);
  expect_flux_near(up, flux_x(0.1, 5.0, 0.2, 1.0, 1.0, p.g_z));
}

TEST(Hllc, PerSideEarthPressure) {
  // Equal depths at rest with k_L > k_R: the momentum flux lies between the two pressures.
  const FaceParams p{9.81, 1.0, 1e-6};
  const Flux f = hllc_flux_x({0.1, 0, 0, 4.0}, {0.1, 0, 0, 0.8}, p);
  EXPECT_LT(f.hu, pressure(4.0, p.g_z, 0.1));
  EXPECT_GT(f.hu, pressure(0.8, p.g_z, 0.1));
}

}  // namespace
