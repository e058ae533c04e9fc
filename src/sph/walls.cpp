// Adami et al. (2012) wall extrapolation (physics/sph-dem.md section 5).
#include "debris/sph/walls.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "debris/sph/pair_buffer.hpp"

namespace debris::sph {
namespace {

// The density and sound speed of the EOS at p = 0, where most markers are (no fluid near, or
// the extrapolation floored at 0): computed once instead of per marker.
struct FreeState {
  double density, sound_speed;
  explicit FreeState(const TaitEquation& eos)
      : density(eos.density(0.0)), sound_speed(eos.sound_speed(density)) {}
};

// One marker k over the packed fluid candidates of its group.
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

template <typename Kernel>
void extrapolate(const GridGeometry& grid, const ParticleSet& f, const CellRanges& fluid_cells,
                 MarkerSet& m, const Kernel kernel, double support2, double reach,
                 const TaitEquation& eos, std::array<double, 3> g, const MarkerAcceleration& a) {
  // Markers in neighbouring cells share their packed fluid candidates.
  const FreeState free(eos);
  for_each_marker_with_fluid(grid, fluid_cells, f, m, reach, [&](long k, CellCandidates& c) {
    extrapolate_one_marker(f, m, kernel, support2, eos, free, g, a, k, c);
  });
}

}  // namespace

void extrapolate_to_markers(const GridGeometry& grid, const ParticleSet& fluid,
                            const CellRanges& fluid_cells, MarkerSet& markers, KernelType kernel,
                            double h, double reach, const TaitEquation& eos,
                            std::array<double, 3> gravity, MarkerAcceleration acceleration) {
  const double support2 = 4.0 * h * h;
  if (kernel == KernelType::wendland_c2) {
    extrapolate(grid, fluid, fluid_cells, markers, WendlandC2(h), support2, reach, eos, gravity,
                acceleration);
  } else {
    extrapolate(grid, fluid, fluid_cells, markers, CubicSpline(h), support2, reach, eos, gravity,
                acceleration);
  }
}

}  // namespace debris::sph
