#pragma once
// The stable step of both discretisations: the CFL rule, capped by the viscous limit that a
// k(div) varying smoothly with the velocity divergence implies.
#include <algorithm>
#include <limits>

namespace debris::shallow {

// 2 nu (1/dx^2 + 1/dy^2) with nu = g_z h |dk/d div| / 2, the viscosity of d_x(1/2 k g_z h^2)
// linearised in d_x u (derived); its explicit limit is dt <= 1 / rate.
inline double viscous_rate(double g_z, double h, double divergence_slope, double inverse_spacing2) {
  return g_z * h * divergence_slope * inverse_spacing2;
}

// dt = C / max(lambda_x/dx + lambda_y/dy), at most 1 / viscous_rate; infinite when all is dry.
inline double limited_time_step(double cfl, double wave_rate, double viscous_rate) {
  if (wave_rate == 0) return std::numeric_limits<double>::infinity();
  const double dt = cfl / wave_rate;
  return viscous_rate > 0 ? std::min(dt, 1.0 / viscous_rate) : dt;
}

}  // namespace debris::shallow
