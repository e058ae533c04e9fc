// Fluxes, eigenvalues and basal normal stress (physics/depth-integrated.md section 1).
#include <gtest/gtest.h>

#include <cmath>

#include "debris/shallow/equations.hpp"

namespace {
using namespace debris::shallow;

TEST(Equations, EigenvalueExampleOfSection1) {
  // beta = 5/4, u = 1, v = 0.5, k g_z h = 1 (k = 1, g_z = 1, h = 1); the doc prints 6 decimals.
  const auto lam = eigenvalues(1.0, 1.0, 1.25, 1.0, 1.0);
  EXPECT_NEAR(lam[0], 0.104356, 1e-6);
  EXPECT_NEAR(lam[1], 1.25, 1e-15);
  EXPECT_NEAR(lam[2], 2.395644, 1e-6);
  EXPECT_NEAR(lambda_max(1.0, 1.0, 1.25, 1.0, 1.0), 2.395644, 1e-6);
  EXPECT_NEAR(lambda_max(-1.0, 1.0, 1.25, 1.0, 1.0), 2.395644, 1e-6);  // symmetric in u
}

TEST(Equations, BetaOneGivesGravityWaves) {
  const double g = 9.81, h = 0.3, u = 0.7, k = 0.8;
  const auto lam = eigenvalues(u, h, 1.0, k, g);
  const double c = std::sqrt(k * g * h);
  EXPECT_DOUBLE_EQ(lam[0], u - c);
  EXPECT_DOUBLE_EQ(lam[2], u + c);
}

TEST(Equations, Fluxes) {
  const double h = 0.2, u = 1.5, v = -0.5, beta = 1.2, k = 0.9, g = 9.0;
  const Flux f = flux_x(h, u, v, beta, k, g);
  EXPECT_DOUBLE_EQ(f.h, h * u);
  EXPECT_DOUBLE_EQ(f.hu, beta * h * u * u + 0.5 * k * g * h * h);
  EXPECT_DOUBLE_EQ(f.hv, beta * h * u * v);
  const Flux gy = flux_y(h, u, v, beta, k, g);
  EXPECT_DOUBLE_EQ(gy.h, h * v);
  EXPECT_DOUBLE_EQ(gy.hu, beta * h * u * v);
  EXPECT_DOUBLE_EQ(gy.hv, beta * h * v * v + 0.5 * k * g * h * h);
}

TEST(Equations, BasalNormalStressIsClippedAtZero) {
  EXPECT_DOUBLE_EQ(basal_normal_stress(0.1, 2.0, 9.0, 0.0), 0.9);
  EXPECT_DOUBLE_EQ(basal_normal_stress(0.1, 2.0, 9.0, 1.0), 0.1 * 13.0);  // concave: more
  EXPECT_DOUBLE_EQ(basal_normal_stress(0.1, 2.0, 9.0, -1.0), 0.1 * 5.0);  // convex: less
  EXPECT_EQ(basal_normal_stress(0.1, 4.0, 9.0, -1.0), 0.0);               // lift-off
}

}  // namespace
