// Sphere contacts (physics/sph-dem.md section 9.2).
#include "debris/dem/contact_geometry.hpp"

#include <cmath>

namespace debris::dem {

std::optional<ContactGeometry> sphere_sphere(const Vec3& x1, double r1, const Vec3& x2, double r2) {
  const Vec3 d = x1 - x2;
  const double reach = r1 + r2, distance2 = dot(d, d);
  if (!(distance2 < reach * reach) || !(distance2 > 0)) return std::nullopt;  // no sqrt apart
  const double distance = std::sqrt(distance2);
  ContactGeometry g;
  g.normal = (1.0 / distance) * d;
  g.overlap = r1 + r2 - distance;
  // Contact point at the middle of the overlap: x_2 + (R_2 - delta/2) n.
  g.arm_1 = -(r1 - 0.5 * g.overlap) * g.normal;
  g.arm_2 = (r2 - 0.5 * g.overlap) * g.normal;
  g.effective_radius = r1 * r2 / (r1 + r2);  // R* (section 9.2)
  return g;
}

std::optional<ContactGeometry> sphere_plane(const Vec3& x, double r, const Vec3& point,
                                            const Vec3& normal) {
  const double height = dot(x - point, normal);
  if (!(height < r)) return std::nullopt;
  ContactGeometry g;
  g.normal = normal;
  g.overlap = r - height;
  g.arm_1 = -height * normal;
  g.arm_2 = {};
  g.effective_radius = r;
  return g;
}

}  // namespace debris::dem
