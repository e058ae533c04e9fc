#pragma once
// The penalty backstop of the boulders (physics/sph-dem.md section 10.1.4): a spring K = 0.1
// m_min/dt^2 pushes out along the normal every SPH particle that has come inside a boulder's
// sphere, and the boulder takes the reaction, so that a particle the markers' pressure did not
// stop (a lone one, a violent impact) is not trapped in the hollow behind them. Section 10.1.4
// names particles closer than dx/2 to the surface, where a plane's first fluid layer rests; the
// lattice's first layer around a sphere lies from 0 to about dx outside its surface, so the
// spring acts inside the surface only, where no particle of fluid at rest is.
#include <cmath>
#include <cstdint>
#include <vector>

#include "debris/dem/vec3.hpp"
#include "debris/sph/neighbour_grid.hpp"
#include "debris/sph/particles.hpp"

namespace debris::coupling {

// Calls visit(i, rx, ry, rz, r) for every particle i of `f` (sorted into `cells` of `grid`, each
// at most `drift` from where it was binned) inside the sphere of centre `c` (wrapped into the
// grid along its periodic axes) and `radius`: r = x_i - c by the minimum image, |r| < radius. In
// cell order.
template <typename Visit>
void for_each_particle_inside(const sph::ParticleSet& f, const sph::GridGeometry& grid,
                              const sph::CellRanges& cells, double drift, const dem::Vec3& c,
                              double radius, Visit&& visit) {
  // Most candidates lie outside: a test on r^2 first (with room for its rounding), the root
  // only for the few within.
  const double outside2 = radius * radius * (1 + 1e-12);
  // The cells within R + drift of the centre: every particle inside the sphere is in them.
  sph::for_each_candidate_run_box(
      grid, cells, c, c, radius + drift,
      [&](std::uint32_t begin, std::uint32_t end, double sx, double sy, double sz) {
        for (std::uint32_t i = begin; i < end; ++i) {
          const double rx = f.x[i] + sx - c[0], ry = f.y[i] + sy - c[1], rz = f.z[i] + sz - c[2];
          const double r2 = rx * rx + ry * ry + rz * rz;
          if (!(r2 < outside2)) continue;
          const double r = std::sqrt(r2);
          if (r < radius) visit(i, rx, ry, rz, r);
        }
      });
}

// The backstop's loads of one force evaluation: per body, the force on it (N; central, so no
// torque about its centre), and the sum of the springs' magnitudes (N).
struct BackstopLoads {
  std::vector<dem::Vec3> force;
  double magnitude = 0;
};

// Adds the springs to the accelerations of the fluid `f` (sorted into `cells` of `grid`, each
// particle at most `drift` from where it was binned) for the spheres of `centres` (wrapped into
// the grid along its periodic axes) and `radii`: a_i += K (R - |r|) r/|r| / m_i for r = x_i - X
// by the minimum image with |r| < R. The bodies in order, each one's particles in cell order,
// so that the sums do not depend on the thread count.
void add_backstop(sph::ParticleSet& f, const sph::GridGeometry& grid, const sph::CellRanges& cells,
                  double drift, const std::vector<dem::Vec3>& centres,
                  const std::vector<double>& radii, double stiffness, BackstopLoads& loads);

}  // namespace debris::coupling
