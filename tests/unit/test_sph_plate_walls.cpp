// The sums that normalise the plates' virtual particle (plate_walls.hpp): against brute-force
// sums over marker layers with a fine in-plane lattice, and the balance of a fluid lattice
// against the plate (pressure and linear shear), which markers give by symmetry.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "debris/sph/kernels.hpp"
#include "debris/sph/plate_walls.hpp"

namespace {
using namespace debris::sph;

struct Sums {
  double gz = 0, mz = 0, q = 0;
};

// For a particle at height d over a plate at z = 0, with layers at depths z' = (m + 1/2) dx
// behind it, each a square lattice of in-plane spacing s (offset from the particle), and
// zeta = d + z': sum_k V_k dW/dz_i -> -P(d), sum_k V_k z' dW/dz_i -> -M(d),
// sum_k V_k zeta F w -> Q(d).
template <typename Kernel>
Sums layer_sums(const Kernel& w, double h, double dx, double d, double s) {
  const double eta2 = 0.01 * h * h;
  const int n = static_cast<int>(std::ceil(2 * h / s)) + 1;
  Sums sums;
  for (int m = 0; (m + 0.5) * dx + d < 2 * h; ++m) {
    const double behind = (m + 0.5) * dx, zeta = d + behind;
    for (int i = -n; i <= n; ++i)
      for (int j = -n; j <= n; ++j) {
        const double x = (i + 0.37) * s, y = (j + 0.61) * s;
        const double r2 = x * x + y * y + zeta * zeta;
        if (r2 >= 4 * h * h) continue;
        const double f = w.gradient_factor(std::sqrt(r2)), v = s * s * dx;
        sums.gz += v * f * zeta;
        sums.mz += v * behind * f * zeta;
        sums.q += v * zeta * f * r2 / (r2 + eta2);
      }
  }
  return sums;
}

template <typename Kernel>
void check_against_layers(KernelType type) {
  const double h = 1.0, dx = h / 1.3;
  const Kernel w(h);
  const PlateIntegrals integrals(type, h, dx);
  for (double d : {0.0, 0.3, 0.65, 1.0, 1.5, 1.9}) {
    const Sums sums = layer_sums(w, h, dx, d, h / 50);
    const PlateIntegrals::Terms t = integrals.at(d);
    // The in-plane sums converge at second order in s: within 1e-3 of their scale (1/h, 1, 1/h^2).
    EXPECT_NEAR(sums.gz, -t.pressure, 1e-3) << "d = " << d;
    EXPECT_NEAR(sums.mz, -t.moment, 1e-3) << "d = " << d;
    EXPECT_NEAR(sums.q, t.viscous, 1e-3) << "d = " << d;
  }
  const PlateIntegrals::Terms near = integrals.at(0.5 * dx);
  EXPECT_GT(near.pressure, 0.1);
  EXPECT_GT(near.moment, 0.01);
  EXPECT_LT(near.viscous, -0.1);
  const PlateIntegrals::Terms far = integrals.at(2 * h - 0.4 * dx);
  EXPECT_EQ(far.pressure, 0.0);
  EXPECT_EQ(far.viscous, 0.0);
}

TEST(PlateIntegrals, MatchSumsOverMarkerLayersWendland) {
  check_against_layers<WendlandC2>(KernelType::wendland_c2);
}

TEST(PlateIntegrals, MatchSumsOverMarkerLayersCubicSpline) {
  check_against_layers<CubicSpline>(KernelType::cubic_spline);
}

// A fluid lattice of spacing dx filling z > 0 (layers at (k + 1/2) dx) against the plate: for a
// particle in layer k, the fluid's sum_j V_j dW/dz_i balances -P (so uniform pressure exerts no
// net force), and for v_x = gamma z the fluid's Morris sum sum_j V_j F w (v_i - v_j) balances the
// plate's (Q/d) v_i (a linear shear exerts none). Markers give this by symmetry; the plate's
// in-plane integrals leave the lattice's in-plane error, measured 0.16% of the first layer's
// terms for Wendland (h/dx = 1.3 and 1.5) and 1.3% for the cubic spline, which is less smooth.
template <typename Kernel>
void check_balance(KernelType type, double h_over_dx, double tolerance) {
  const double dx = 1.0, h = h_over_dx * dx, eta2 = 0.01 * h * h;
  const Kernel w(h);
  const PlateIntegrals integrals(type, h, dx);
  const PlateIntegrals::Terms first = integrals.at(0.5 * dx);
  for (int k = 0; k < 3; ++k) {
    const double d = (k + 0.5) * dx;
    double gz = 0, shear = 0;
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j)
        for (int l = 0; l < 8; ++l) {
          const double dz = d - (l + 0.5) * dx, r2 = i * i + j * j + dz * dz;
          if (r2 >= 4 * h * h || r2 == 0) continue;
          const double f = w.gradient_factor(std::sqrt(r2));
          gz += f * dz;
          shear += f * r2 / (r2 + eta2) * dz;  // v_i - v_j = gamma dz, gamma = 1
        }
    const PlateIntegrals::Terms t = integrals.at(d);
    std::printf(
        "h/dx %.1f, layer %d: imbalance %.2e (pressure), %.2e (shear) of the first layer's\n",
        h_over_dx, k, (gz - t.pressure) / first.pressure, (shear + t.viscous) / first.viscous);
    EXPECT_NEAR(gz - t.pressure, 0.0, tolerance * first.pressure) << "layer " << k;
    EXPECT_NEAR(shear + t.viscous, 0.0, tolerance * std::abs(first.viscous)) << "layer " << k;
  }
}

TEST(PlateIntegrals, BalanceAFluidLattice) {
  check_balance<WendlandC2>(KernelType::wendland_c2, 1.3, 2e-3);
  check_balance<WendlandC2>(KernelType::wendland_c2, 1.5, 2e-3);
  check_balance<CubicSpline>(KernelType::cubic_spline, 1.3, 2e-2);
}

}  // namespace
