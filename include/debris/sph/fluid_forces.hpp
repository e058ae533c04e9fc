#pragma once
// The fluid pair loop (physics/sph-dem.md sections 4, 5): for every fluid particle, one gather
// over its fluid neighbours, the wall markers and the markers of moving bodies, giving its
// acceleration and density rate. Writes only particle i (no scatter), so the result does not
// depend on the thread count. The bodies' loads are the reactions of their markers' pairs.
#include <array>
#include <cstdint>
#include <vector>

#include "debris/dem/vec3.hpp"
#include "debris/sph/body_grids.hpp"
#include "debris/sph/config.hpp"
#include "debris/sph/equation_of_state.hpp"
#include "debris/sph/neighbour_grid.hpp"
#include "debris/sph/particles.hpp"
#include "debris/sph/walls.hpp"

namespace debris::sph {

struct FluidForceParameters {
  KernelType kernel = KernelType::wendland_c2;
  double h = 0;            // smoothing length
  double fluid_reach = 0;  // search radius among fluid: 2h + drift since the last sort
  // The fluid's bounding box at this evaluation (bounds_of); the default, all of space, lets
  // the markers' passes skip no group.
  Bounds fluid_bounds = Bounds::all();
  double sound_speed = 0;  // c_0 (density diffusion)
  double delta = 0;        // density diffusion coefficient; 0 or DensityDiffusion::none: off
  double hydrostatic_density = 0;  // rho_0 / c_0^2 for Fourtakas et al. (2019), 0 for Molteni
  double alpha = 0, beta = 0;      // artificial viscosity
  double viscosity = 0;            // dynamic viscosity mu of the fluid; 0: no laminar term
  bool no_slip_walls = true;
  std::array<double, 3> gravity{};
};

// A set of boundary markers, sorted by cell, with its cell ranges: the fixed walls (section 5).
// Null or empty: none.
struct MarkerCells {
  const MarkerSet* markers = nullptr;
  const CellRanges* cells = nullptr;
  // Optional, per grid cell: nonzero where a group of fluid cells starting there may have
  // markers within the support; elsewhere the set is skipped (and its ranges need not hold).
  const std::uint8_t* near = nullptr;
  bool empty() const { return markers == nullptr || markers->size() == 0; }
};

// The markers of the moving bodies (section 10.2), in their bodies' grids, indexed for searches
// within the support from spans of kBodySpanCells fluid cells. Null or empty: none.
struct BodyMarkers {
  const MarkerSet* markers = nullptr;
  const BodyGrids* grids = nullptr;
  // Per marker, for the bodies' loads: its body (of `bodies`) and its arm x_k - X_c.
  const std::uint32_t* body = nullptr;
  const dem::Vec3* arm = nullptr;
  std::size_t bodies = 0;
  bool empty() const { return markers == nullptr || markers->size() == 0; }
};

// The SPH loads on each moving body (section 10.1): F_B = sum of f_k = -sum_i m_i a_ik over its
// markers' pairs and T_B = sum of (x_k - X_c) x f_k.
struct BodyLoads {
  std::vector<dem::Vec3> force, torque;
};

// The interacting ordered pairs (r < 2h), fluid-fluid plus fluid-marker, of one evaluation,
// and the fewest any one particle has (section 3; 0 for no particle).
struct PairCount {
  long pairs = 0, fewest = 0;
};

// Sets ax, ay, az and density_rate of every fluid particle from the current x, v, density,
// pressure and sound_speed (and the markers' extrapolated state). Returns the pair counts.
// With `loads`, also the bodies' loads: each body marker pair's reaction, -m_i times the very
// a_ik that particle i gathers (so bitwise its negative), reduced in a fixed order (by chunk of
// the loop's groups, each chunk in particle and pair order), the same for any thread count.
PairCount fluid_forces(const GridGeometry& grid, ParticleSet& fluid, const CellRanges& fluid_cells,
                       MarkerCells walls, BodyMarkers bodies, const FluidForceParameters& p,
                       BodyLoads* loads = nullptr);

// The pair loop takes the fluid cells in groups of this many along x; a group shares its
// packed candidates.
inline constexpr long kGroupCells = 3;
// The body markers are packed once per span of this many cells along x (whole groups) and
// shared by the span's groups: fewer searches of the bodies' grids, for a few more candidates
// per particle.
inline constexpr long kBodySpanCells = 3 * kGroupCells;

// Per grid cell: 1 where a group of fluid cells of the pair loop starting at that cell may have
// one of the markers sorted into `marker_cells` within the support of its particles, 0
// elsewhere; the `near` of MarkerCells for markers that never move (the walls). `reach` is the
// largest distance from a group's cells at which such a pair can form: the support plus the
// drift its particles may have made since they were sorted into their cells.
std::vector<std::uint8_t> groups_near_markers(const GridGeometry& grid,
                                              const CellRanges& marker_cells, double reach);

// The reaction of the fluid on every marker of `markers` (section 10.2; `groups` as for
// for_each_marker_with_fluid): f_k = -sum_i m_i a_ik over the fluid neighbours i of marker k,
// where a_ik is the acceleration fluid_forces gives i from k, computed by the same function,
// so that each pair's force and reaction cancel. Writes one force (N) per marker, in marker
// order, to force_x, force_y, force_z.
void marker_reactions(const GridGeometry& grid, const ParticleSet& fluid,
                      const CellRanges& fluid_cells, const MarkerSet& markers,
                      const std::vector<long>& groups, const FluidForceParameters& p,
                      std::vector<double>& force_x, std::vector<double>& force_y,
                      std::vector<double>& force_z);

}  // namespace debris::sph
