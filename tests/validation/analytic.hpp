#pragma once
// Closed-form solutions the shallow solvers are checked against (physics/depth-integrated.md
// section 7).
#include <cmath>

namespace debris::test {

// Ritter (1892): depth at x, t of a layer h0 at rest behind x0 = 0 over a dry horizontal
// frictionless bed, gravity g (section 7.1).
inline double ritter_depth(double x, double t, double h0, double g = 9.81) {
  const double c0 = std::sqrt(g * h0);
  if (x <= -c0 * t) return h0;
  if (x >= 2 * c0 * t) return 0.0;
  const double a = c0 - x / (2 * t);
  return 4.0 / (9.0 * g) * a * a;
}

}  // namespace debris::test
