// Earth-pressure coefficients: table of physics/depth-integrated.md section 2.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "debris/shallow/earth_pressure.hpp"

namespace {
using namespace debris::shallow;

double rad(double deg) { return deg * M_PI / 180.0; }

struct Row {
  double phi_int, phi_bed, k_act, k_pass, k_mid, ky_act_a, ky_pass_a, ky_act_p, ky_pass_p;
};

// The table is printed to 6 decimals, so 1e-6 is its resolution.
constexpr double kTableTol = 1e-6;

TEST(EarthPressure, TableOfSection2) {
  const Row rows[] = {
      {40, 30, 0.818461, 3.997892, 2.408176, 0.324788, 1.493672, 0.892654, 4.105238},
      {40, 29, 0.763509, 4.052844, 2.408176, 0.314974, 1.448535, 0.902469, 4.150375},
      {37.3, 28.5, 0.817184, 3.504147, 2.160666, 0.357996, 1.459188, 0.887343, 3.616804},
      {35, 25, 0.705242, 3.255920, 1.980581, 0.363578, 1.341664, 0.907412, 3.348508},
      {30, 20, 0.631656, 2.701678, 1.666667, 0.407914, 1.223742, 0.925419, 2.776258},
      {40, 40, 2.408176, 2.408176, 2.408176, 0.608721, 2.799455, 0.608721, 2.799455},
  };
  for (const Row& r : rows) {
    SCOPED_TRACE(testing::Message() << r.phi_int << "/" << r.phi_bed);
    const double pi = rad(r.phi_int), pb = rad(r.phi_bed);
    const double ka = k_active(pi, pb), kp = k_passive(pi, pb);
    EXPECT_NEAR(ka, r.k_act, kTableTol);
    EXPECT_NEAR(kp, r.k_pass, kTableTol);
    EXPECT_NEAR(k_mid(pi), r.k_mid, kTableTol);
    EXPECT_NEAR(0.5 * (ka + kp), k_mid(pi), 1e-12);  // exact identity, round-off only
    EXPECT_NEAR(k_cross_active(ka, pb), r.ky_act_a, kTableTol);
    EXPECT_NEAR(k_cross_passive(ka, pb), r.ky_pass_a, kTableTol);
    EXPECT_NEAR(k_cross_active(kp, pb), r.ky_act_p, kTableTol);
    EXPECT_NEAR(k_cross_passive(kp, pb), r.ky_pass_p, kTableTol);
  }
}

TEST(EarthPressure, EqualAnglesAreFiniteThanksToTheClamp) {
  const double phi = rad(40);
  EXPECT_TRUE(std::isfinite(k_active(phi, phi)));
  EXPECT_EQ(k_active(phi, phi), k_passive(phi, phi));
}

EarthPressureConfig mode(EarthPressureMode m, double eps = 0.1) {
  EarthPressureConfig c;
  c.mode = m;
  c.divergence_scale = eps;
  return c;
}

TEST(EarthPressure, ModesAndLimits) {
  const double pi = rad(40), pb = rad(29);
  const double ka = k_active(pi, pb), kp = k_passive(pi, pb), km = k_mid(pi);

  EarthPressureConfig constant;
  constant.constant_value = 1.0;
  const EarthPressure c(constant, pi, pb);
  EXPECT_EQ(c.coefficient(5.0, 1.0), 1.0);
  EXPECT_EQ(c.k_max(), 1.0);

  const EarthPressure sw(mode(EarthPressureMode::active_passive), pi, pb);
  EXPECT_EQ(sw.coefficient(0.2, 1.0), ka);   // extending
  EXPECT_EQ(sw.coefficient(-0.2, 1.0), kp);  // compressing
  EXPECT_EQ(sw.coefficient(0.05, 1.0), km);  // dead band
  EXPECT_EQ(sw.coefficient(-0.1, 1.0), km);  // |div| = eps_div is inside the band
  EXPECT_EQ(sw.k_max(), kp);

  const EarthPressure reg(mode(EarthPressureMode::regularised), pi, pb);
  EXPECT_NEAR(reg.coefficient(0.0, 1.0), km, 1e-15);
  EXPECT_NEAR(reg.coefficient(10.0, 1.0), ka, 1e-12);  // tanh(100) = 1 to round-off
  EXPECT_NEAR(reg.coefficient(-10.0, 1.0), kp, 1e-12);
  EXPECT_NEAR(reg.coefficient(0.1, 1.0), km - 0.5 * (kp - ka) * std::tanh(1.0), 1e-14);
  EXPECT_EQ(reg.k_max(), kp);
}

TEST(EarthPressure, ChordSlopeFromZeroDivergence) {
  const double pi = rad(40), pb = rad(29);
  const EarthPressure reg(mode(EarthPressureMode::regularised), pi, pb);
  // The chord (k(div) - k(0)) / div, also where tanh saturates (div = 10 eps_div and beyond).
  for (double div : {-30.0, -1.0, -0.05, 1e-3, 0.1, 1.0, 30.0}) {
    const double chord = (reg.coefficient(div, 1.0) - reg.coefficient(0.0, 1.0)) / div;
    EXPECT_NEAR(reg.chord_slope(div, 1.0), chord, 1e-12 * std::abs(chord)) << div;
    EXPECT_LT(reg.chord_slope(div, 1.0), 0.0) << div;
  }
  // Its limit at div = 0 is the tangent there, the largest |dk/d div|.
  EXPECT_NEAR(reg.chord_slope(1e-12, 1.0), -reg.max_divergence_slope(),
              1e-15 * reg.max_divergence_slope());
  EXPECT_EQ(reg.chord_slope(0.0, 1.0), -reg.max_divergence_slope());
  // Constant and switched k have no chord; nor does a node held at rest.
  EXPECT_EQ(EarthPressure(mode(EarthPressureMode::active_passive), pi, pb).chord_slope(1.0, 1.0),
            0.0);
  EarthPressureConfig at_rest = mode(EarthPressureMode::regularised);
  at_rest.hydrostatic_at_rest = true;
  at_rest.speed_at_rest = 1e-3;
  EXPECT_EQ(EarthPressure(at_rest, pi, pb).chord_slope(1.0, 5e-4), 0.0);
}

TEST(EarthPressure, HydrostaticAtRest) {
  EarthPressureConfig cfg = mode(EarthPressureMode::regularised);
  cfg.hydrostatic_at_rest = true;
  cfg.speed_at_rest = 1e-3;
  const EarthPressure ep(cfg, rad(40), rad(29));
  EXPECT_EQ(ep.coefficient(-1.0, 5e-4), 1.0);
  EXPECT_GT(ep.coefficient(-1.0, 2e-3), 4.0);
}

TEST(EarthPressure, RejectsBadConfigurations) {
  EXPECT_THROW(EarthPressure(mode(EarthPressureMode::regularised, 0.0), rad(40), rad(29)),
               std::invalid_argument);
  EXPECT_THROW(EarthPressure(mode(EarthPressureMode::active_passive), rad(30), rad(35)),
               std::invalid_argument);
  EarthPressureConfig c;
  c.constant_value = -1;
  EXPECT_THROW(EarthPressure(c, rad(40), rad(29)), std::invalid_argument);
}

}  // namespace
