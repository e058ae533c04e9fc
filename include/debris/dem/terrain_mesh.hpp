#pragma once
// The terrain surface as DEM wall triangles (physics/sph-dem.md section 9.1: terrain meshes
// with a halo), so that boulders roll on the same bed the SPH fluid's markers line.
#include <cstdint>
#include <vector>

#include "debris/dem/system.hpp"
#include "debris/terrain/surface.hpp"

namespace debris::dem {

// The surface over the bed coordinates [x0, x1] x [y0, y1] on a grid of cells of about
// `spacing` (at most 1 << 20 cells: throws std::invalid_argument beyond), two triangles per
// cell, each vertex moved by `halo` against the local upward normal, so that the halo's outer
// surface is the terrain; all of them one surface `surface`.
std::vector<TriangleWall> terrain_triangles(const terrain::Surface& bed, double x0, double x1,
                                            double y0, double y1, double spacing, double halo,
                                            std::uint32_t surface);

}  // namespace debris::dem
