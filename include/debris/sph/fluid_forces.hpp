#pragma once
// The fluid pair loop (physics/sph-dem.md sections 4, 5): for every fluid particle, one gather
// over its fluid neighbours and the wall markers, giving its acceleration and density rate.
// Writes only particle i (no scatter), so the result does not depend on the thread count.
#include <array>
#include <cstdint>

#include "debris/sph/config.hpp"
#include "debris/sph/neighbour_grid.hpp"
#include "debris/sph/particles.hpp"

namespace debris::sph {

struct FluidForceParameters {
  KernelType kernel = KernelType::wendland_c2;
  double h = 0;            // smoothing length
  double fluid_reach = 0;  // search radius among fluid: 2h + drift since the last sort
  double sound_speed = 0;  // c_0 (density diffusion)
  double delta = 0;        // density diffusion coefficient; 0 or DensityDiffusion::none: off
  double hydrostatic_density = 0;  // rho_0 / c_0^2 for Fourtakas et al. (2019), 0 for Molteni
  double alpha = 0, beta = 0;      // artificial viscosity
  double viscosity = 0;            // dynamic viscosity mu of the fluid; 0: no laminar term
  bool no_slip_walls = true;
  std::array<double, 3> gravity{};
};

// Sets ax, ay, az and density_rate of every fluid particle from the current x, v, density,
// pressure and sound_speed (and the markers' extrapolated state). Returns the number of
// interacting ordered pairs (r < 2h), fluid-fluid plus fluid-marker.
long fluid_forces(const GridGeometry& grid, ParticleSet& fluid, const CellRanges& fluid_cells,
                  const MarkerSet& markers, const CellRanges& marker_cells,
                  const FluidForceParameters& p);

}  // namespace debris::sph
