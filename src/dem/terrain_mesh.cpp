// Terrain meshes for the DEM walls (physics/sph-dem.md section 9.1).
#include "debris/dem/terrain_mesh.hpp"

#include <cmath>
#include <stdexcept>

namespace debris::dem {

std::vector<TriangleWall> terrain_triangles(const terrain::Surface& bed, double x0, double x1,
                                            double y0, double y1, double spacing, double halo,
                                            std::uint32_t surface) {
  if (!(x1 > x0) || !(y1 > y0) || !(spacing > 0) || !(halo >= 0))
    throw std::invalid_argument("terrain mesh: empty range, spacing <= 0 or halo < 0");
  const long nx = std::max(1L, std::lround((x1 - x0) / spacing));
  const long ny = std::max(1L, std::lround((y1 - y0) / spacing));
  if (static_cast<double>(nx) * static_cast<double>(ny) > double(1 << 20))
    throw std::invalid_argument("terrain mesh: more than 2^20 cells; use a larger spacing");
  const double hx = (x1 - x0) / nx, hy = (y1 - y0) / ny;
  // Vertex (i, j): the bed point moved by the halo along -n, n = (dp/dx x dp/dy)/|...|.
  const auto vertex = [&](long i, long j) {
    const double x = x0 + i * hx, y = y0 + j * hy, e = 0.25 * std::min(hx, hy);
    const auto p = bed.position(x, y);
    const auto px = bed.position(x + e, y), mx = bed.position(x - e, y);
    const auto py = bed.position(x, y + e), my = bed.position(x, y - e);
    const Vec3 tx{px[0] - mx[0], px[1] - mx[1], px[2] - mx[2]};
    const Vec3 ty{py[0] - my[0], py[1] - my[1], py[2] - my[2]};
    const Vec3 n = cross(tx, ty);
    const double length = norm(n);
    return Vec3{p[0], p[1], p[2]} - (halo / length) * n;
  };
  std::vector<Vec3> v(static_cast<std::size_t>((nx + 1) * (ny + 1)));
  for (long j = 0; j <= ny; ++j)
    for (long i = 0; i <= nx; ++i) v[j * (nx + 1) + i] = vertex(i, j);
  std::vector<TriangleWall> t;
  t.reserve(static_cast<std::size_t>(2 * nx * ny));
  for (long j = 0; j < ny; ++j) {
    for (long i = 0; i < nx; ++i) {
      const Vec3& a = v[j * (nx + 1) + i];
      const Vec3& b = v[j * (nx + 1) + i + 1];
      const Vec3& c = v[(j + 1) * (nx + 1) + i + 1];
      const Vec3& d = v[(j + 1) * (nx + 1) + i];
      t.push_back({a, b, c, halo, surface});
      t.push_back({a, c, d, halo, surface});
    }
  }
  return t;
}

}  // namespace debris::dem
