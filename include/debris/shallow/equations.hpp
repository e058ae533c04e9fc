#pragma once
// Savage–Hutter depth-integrated equations in slope-fitted coordinates: fluxes, eigenvalues
// and basal normal stress (physics/depth-integrated.md section 1). Header-only: these run per
// node / face in the hot loops.
#include <algorithm>
#include <array>
#include <cmath>

namespace debris::shallow {

// A flux (or state) vector: mass, x-momentum, y-momentum.
struct Flux {
  double h = 0;
  double hu = 0;
  double hv = 0;
};

// Depth-integrated earth pressure / density, 1/2 k g_z h^2 (section 1).
inline double pressure(double k, double g_z, double h) { return 0.5 * k * g_z * h * h; }

// F(q) = (hu, beta h u^2 + 1/2 k_x g_z h^2, beta h u v) (section 1).
inline Flux flux_x(double h, double u, double v, double beta, double k, double g_z) {
  const double hu = h * u;
  return {hu, beta * hu * u + pressure(k, g_z, h), beta * hu * v};
}

// G(q) = (hv, beta h u v, beta h v^2 + 1/2 k_y g_z h^2) (section 1).
inline Flux flux_y(double h, double u, double v, double beta, double k, double g_z) {
  const double hv = h * v;
  return {hv, beta * hv * u, beta * hv * v + pressure(k, g_z, h)};
}

// sqrt(beta (beta-1) u_n^2 + k g_z h): the half-width of the acoustic fan (section 1).
inline double celerity(double u_n, double h, double beta, double k, double g_z) {
  return std::sqrt(beta * (beta - 1.0) * u_n * u_n + k * g_z * h);
}

// lambda_{1,2,3} = beta u_n -/+ celerity, beta u_n, frozen k (section 1).
inline std::array<double, 3> eigenvalues(double u_n, double h, double beta, double k,
                                         double g_z) {
  const double c = celerity(u_n, h, beta, k, g_z);
  return {beta * u_n - c, beta * u_n, beta * u_n + c};
}

// lambda_max = |beta u_n| + celerity (section 1).
inline double lambda_max(double u_n, double h, double beta, double k, double g_z) {
  return std::abs(beta * u_n) + celerity(u_n, h, beta, k, g_z);
}

// N_b = max(h (g_z + kappa u^2), 0), basal normal stress / density, downslope u (section 1).
inline double basal_normal_stress(double h, double u, double g_z, double kappa) {
  return std::max(h * (g_z + kappa * u * u), 0.0);
}

}  // namespace debris::shallow
