#pragma once
// One marker's Adami et al. (2012) extrapolation from its packed fluid candidates
// (physics/sph-dem.md sections 5, 10.2), for the passes over the walls' and the bodies'
// markers (walls.cpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "debris/sph/equation_of_state.hpp"
#include "debris/sph/pair_buffer.hpp"
#include "debris/sph/particles.hpp"
#include "debris/sph/walls.hpp"

namespace debris::sph {

// The density and sound speed of the EOS at p = 0, where most markers are (no fluid near, or
// the extrapolation floored at 0): computed once instead of per marker.
struct FreeState {
  double density, sound_speed;
  explicit FreeState(const TaitEquation& eos)
      : density(eos.density(0.0)), sound_speed(eos.sound_speed(density)) {}
};

// Marker k from the packed fluid candidates of its group (selected here, within the support:
// c.hit holds the pairs afterwards); the formulas of extrapolate_to_markers.
template <typename Kernel>
void extrapolate_one_marker(const ParticleSet& f, MarkerSet& m, const Kernel& kernel,
                            double support2, const TaitEquation& eos, const FreeState& free,
                            std::array<double, 3> g, const MarkerAcceleration& a, long k,
                            CellCandidates& c) {
  if (a.x) g = {g[0] - a.x[k], g[1] - a.y[k], g[2] - a.z[k]};  // g - a_k
  const double xk = m.x[k], yk = m.y[k], zk = m.z[k];
  c.select(xk, yk, zk, support2, ~std::uint32_t{0});
  const double* __restrict pressure = f.pressure.data();
  const double* __restrict density = f.density.data();
  const double* __restrict fvx = f.vx.data();
  const double* __restrict fvy = f.vy.data();
  const double* __restrict fvz = f.vz.data();
  double sum_w = 0, sum_pw = 0, rx = 0, ry = 0, rz = 0, vx = 0, vy = 0, vz = 0;
  for (int n = 0; n < c.hits; ++n) {
    const std::uint32_t h = c.hit[n], j = c.j[h];
    const double dx = xk - c.x[h], dy = yk - c.y[h], dz = zk - c.z[h];
    const double w = kernel.value(std::sqrt(c.r2[h]));
    sum_w += w;
    sum_pw += pressure[j] * w;
    const double rho_w = density[j] * w;
    rx += rho_w * dx;
    ry += rho_w * dy;
    rz += rho_w * dz;
    vx += fvx[j] * w;
    vy += fvy[j] * w;
    vz += fvz[j] * w;
  }
  if (sum_w > 0) {
    const double p = (sum_pw + g[0] * rx + g[1] * ry + g[2] * rz) / sum_w;
    m.pressure[k] = std::max(p, 0.0);
    m.ghost_vx[k] = 2.0 * m.wall_vx[k] - vx / sum_w;
    m.ghost_vy[k] = 2.0 * m.wall_vy[k] - vy / sum_w;
    m.ghost_vz[k] = 2.0 * m.wall_vz[k] - vz / sum_w;
  } else {
    m.pressure[k] = 0.0;
    m.ghost_vx[k] = m.wall_vx[k];
    m.ghost_vy[k] = m.wall_vy[k];
    m.ghost_vz[k] = m.wall_vz[k];
  }
  if (m.pressure[k] == 0.0) {
    m.density[k] = free.density;
    m.sound_speed[k] = free.sound_speed;
  } else {
    m.density[k] = eos.density(m.pressure[k]);
    m.sound_speed[k] = eos.sound_speed(m.density[k]);
  }
}

}  // namespace debris::sph
