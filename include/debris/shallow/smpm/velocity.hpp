#pragma once
// Velocity of a node from its conserved state, desingularised near dry (SMPM).
#include <cmath>

namespace debris::shallow::smpm {

// u = sqrt(2) h m / sqrt(h^4 + max(h^4, eps^4)) (Kurganov & Petrova 2007, eq. 2.17); 0 if dry.
// For h >= eps this is m/h, returned exactly so that thick states are untouched bit for bit;
// below eps it is evaluated in r = h/eps (no underflow of eps^4) and tends to 0 with h.
inline double node_velocity(double h, double m, double h_dry, double eps) {
  if (!(h >= h_dry) || h <= 0) return 0.0;
  if (h >= eps) return m / h;
  const double r = h / eps;
  return std::sqrt(2.0) * r * (m / eps) / std::sqrt(r * r * r * r + 1.0);
}

}  // namespace debris::shallow::smpm
