// The boulders' penalty backstop (physics/sph-dem.md section 10.1.4).
#include "debris/coupling/boulder_backstop.hpp"

namespace debris::coupling {

void add_backstop(sph::ParticleSet& f, const sph::GridGeometry& grid, const sph::CellRanges& cells,
                  double drift, const std::vector<dem::Vec3>& centres,
                  const std::vector<double>& radii, double stiffness, BackstopLoads& loads) {
  loads.force.assign(centres.size(), dem::Vec3{});
  loads.magnitude = 0;
  if (f.size() == 0) return;
  for (std::size_t b = 0; b < centres.size(); ++b) {
    const double radius = radii[b];
    dem::Vec3& on_body = loads.force[b];
    for_each_particle_inside(f, grid, cells, drift, centres[b], radius,
                             [&](std::uint32_t i, double rx, double ry, double rz, double r) {
                               if (!(r > 0)) return;
                               // F = K (R - |r|) along r/|r| on the particle, -F on the body
                               // (section 10.1.4).
                               const double spring = stiffness * (radius - r), scale = spring / r;
                               f.ax[i] += scale * rx / f.mass[i];
                               f.ay[i] += scale * ry / f.mass[i];
                               f.az[i] += scale * rz / f.mass[i];
                               on_body[0] -= scale * rx;
                               on_body[1] -= scale * ry;
                               on_body[2] -= scale * rz;
                               loads.magnitude += spring;
                             });
  }
}

}  // namespace debris::coupling
