#pragma once
// Closed-form solutions the solvers are checked against (physics/depth-integrated.md section 7,
// physics/sph-dem.md section 12).
#include <cmath>
#include <numbers>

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

// Plane Poiseuille flow started from rest between plates at y = 0 and L, body force F per unit
// mass, kinematic viscosity nu (Morris et al. 1997; physics/sph-dem.md section 12.2):
// v_x(y, t) = F/(2 nu) y (L - y) - sum_n 4 F L^2/(nu pi^3 (2n+1)^3) sin((2n+1) pi y/L)
//             exp(-(2n+1)^2 pi^2 nu t / L^2).
inline double poiseuille_velocity(double y, double t, double force, double nu, double gap) {
  double v = force / (2 * nu) * y * (gap - y);
  for (int n = 0; n < 200; ++n) {
    const double k = 2 * n + 1;
    v -= 4 * force * gap * gap / (nu * std::pow(std::numbers::pi, 3) * k * k * k) *
         std::sin(k * std::numbers::pi * y / gap) *
         std::exp(-k * k * std::numbers::pi * std::numbers::pi * nu * t / (gap * gap));
  }
  return v;
}

// Its wall shear per unit density, tau_w / rho = F L/2 - sum_n 4 F L/(pi^2 (2n+1)^2)
// exp(-(2n+1)^2 pi^2 nu t / L^2) (section 12.2).
inline double poiseuille_wall_shear(double t, double force, double nu, double gap) {
  double tau = 0.5 * force * gap;
  for (int n = 0; n < 2000; ++n) {
    const double k = 2 * n + 1;
    tau -= 4 * force * gap / (std::numbers::pi * std::numbers::pi * k * k) *
           std::exp(-k * k * std::numbers::pi * std::numbers::pi * nu * t / (gap * gap));
  }
  return tau;
}

}  // namespace debris::test
