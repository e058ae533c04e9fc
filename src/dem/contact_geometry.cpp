// Sphere contacts (physics/sph-dem.md section 9.2).
#include "debris/dem/contact_geometry.hpp"

#include <algorithm>
#include <cmath>

namespace debris::dem {

Vec3 closest_point_on_triangle(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c,
                               bool& on_face) {
  // Ericson (2005) section 5.1.5: the barycentric tests of each vertex and edge region.
  on_face = false;
  const Vec3 ab = b - a, ac = c - a, ax = x - a;
  const double d1 = dot(ab, ax), d2 = dot(ac, ax);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bx = x - b;
  const double d3 = dot(ab, bx), d4 = dot(ac, bx);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cx = x - c;
  const double d5 = dot(ab, cx), d6 = dot(ac, cx);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  // Strictly inside: a point on an edge shared by two faces is an edge contact of both.
  on_face = std::min({va, vb, vc}) > 1e-12 * (va + vb + vc);
  const double denominator = 1.0 / (va + vb + vc);
  return a + (vb * denominator) * ab + (vc * denominator) * ac;
}

Vec3 closest_point_on_segment(const Vec3& x, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double length2 = dot(ab, ab);
  if (!(length2 > 0)) return a;
  const double t = std::clamp(dot(x - a, ab) / length2, 0.0, 1.0);
  return a + t * ab;
}

std::optional<ContactGeometry> sphere_feature(const Vec3& x, double r, const Vec3& closest,
                                              double halo) {
  const Vec3 d = x - closest;
  const double reach = r + halo, distance2 = dot(d, d);
  if (!(distance2 < reach * reach) || !(distance2 > 0)) return std::nullopt;
  const double distance = std::sqrt(distance2);
  ContactGeometry g;
  g.normal = (1.0 / distance) * d;
  g.overlap = reach - distance;
  g.arm_1 = -(distance - halo) * g.normal;  // to the halo's surface
  g.arm_2 = {};
  g.effective_radius = r;
  return g;
}

}  // namespace debris::dem
