// Limited Coulomb update (physics/depth-integrated.md section 3).
#include <gtest/gtest.h>

#include <cmath>

#include "debris/shallow/friction.hpp"

namespace {
using namespace debris::shallow;

TEST(Friction, BelowThresholdStopsExactly) {
  const Momentum m = coulomb_limited(0.1, {0.03, -0.04}, 0.05, 1e-6);  // |m| = 0.05 = Pi
  EXPECT_EQ(m.hu, 0.0);
  EXPECT_EQ(m.hv, 0.0);
  const Momentum r = coulomb_limited(0.1, {0.0, 0.0}, 0.0, 1e-6);  // rest stays rest
  EXPECT_EQ(r.hu, 0.0);
  EXPECT_EQ(r.hv, 0.0);
}

TEST(Friction, SlowsAlongTheMomentumNeverReverses) {
  const Momentum in{0.3, -0.4};  // |m| = 0.5
  const Momentum m = coulomb_limited(0.1, in, 0.2, 1e-6);
  EXPECT_NEAR(std::hypot(m.hu, m.hv), 0.3, 1e-15);
  EXPECT_NEAR(m.hu / m.hv, in.hu / in.hv, 1e-15);  // same direction
  for (double pi : {0.0, 0.1, 0.4999, 0.5, 0.6, 10.0}) {
    const Momentum o = coulomb_limited(0.1, in, pi, 1e-6);
    EXPECT_GE(o.hu * in.hu, 0.0);  // never reversed
    EXPECT_GE(o.hv * in.hv, 0.0);
    EXPECT_LE(std::hypot(o.hu, o.hv), 0.5);
  }
}

TEST(Friction, DryCellsHaveNoMomentum) {
  const Momentum m = coulomb_limited(1e-7, {1.0, 1.0}, 0.0, 1e-6);
  EXPECT_EQ(m.hu, 0.0);
  EXPECT_EQ(m.hv, 0.0);
}

TEST(Friction, Impulse) { EXPECT_DOUBLE_EQ(friction_impulse(0.01, 0.5, 2.0), 0.01); }

}  // namespace
