// The boulders' penalty backstop (physics/sph-dem.md section 10.1.4).
#include "debris/coupling/boulder_backstop.hpp"

#include <cmath>

namespace debris::coupling {

void add_backstop(sph::ParticleSet& f, const sph::GridGeometry& grid, const sph::CellRanges& cells,
                  double drift, const std::vector<dem::Vec3>& centres,
                  const std::vector<double>& radii, double stiffness, BackstopLoads& loads) {
  loads.force.assign(centres.size(), dem::Vec3{});
  loads.magnitude = 0;
  if (f.size() == 0) return;
  for (std::size_t b = 0; b < centres.size(); ++b) {
    const dem::Vec3& c = centres[b];
    const double radius = radii[b];
    dem::Vec3& on_body = loads.force[b];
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
            if (!(r < radius) || !(r > 0)) continue;
            // F = K (R - |r|) along r/|r| on the particle, -F on the body (section 10.1.4).
            const double spring = stiffness * (radius - r), scale = spring / r;
            f.ax[i] += scale * rx / f.mass[i];
            f.ay[i] += scale * ry / f.mass[i];
            f.az[i] += scale * rz / f.mass[i];
            on_body[0] -= scale * rx;
            on_body[1] -= scale * ry;
            on_body[2] -= scale * rz;
            loads.magnitude += spring;
          }
        });
  }
}

}  // namespace debris::coupling
