#pragma once
// Contact detection for spheres: against another sphere, an infinite plane wall, and the
// features of finite walls (triangles, segments) with a halo (physics/sph-dem.md sections
// 9.1, 9.2).
#include <cmath>
#include <optional>

#include "debris/dem/contact_model.hpp"

namespace debris::dem {

// Two spheres overlap when |x_1 - x_2| < R_1 + R_2: n = (x_1 - x_2)/|x_1 - x_2|, delta =
// R_1 + R_2 - |x_1 - x_2|, the contact point midway through the overlap.
inline std::optional<ContactGeometry> sphere_sphere(const Vec3& x1, double r1, const Vec3& x2,
                                                    double r2) {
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

// A sphere against the plane through `point` with unit normal `normal` (towards the sphere's
// side): delta = R - (x - point) . normal; body 2 is the wall, R* = R, the contact point on
// the plane, the wall's arm 0.
inline std::optional<ContactGeometry> sphere_plane(const Vec3& x, double r, const Vec3& point,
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

// The point of the triangle (a, b, c) closest to x, by its Voronoi regions (Ericson 2005,
// Real-Time Collision Detection, section 5.1.5); `on_face` is set when it lies strictly inside
// the face rather than on an edge or a vertex.
Vec3 closest_point_on_triangle(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c,
                               bool& on_face);
// The point of the segment [a, b] closest to x.
Vec3 closest_point_on_segment(const Vec3& x, const Vec3& a, const Vec3& b);

// A sphere against a wall feature (the closest point p of a triangle or segment) surrounded by
// a halo of thickness R_h, as sphero-polyhedra are (section 9.1): contact when |x - p| < R +
// R_h, with n = (x - p)/|x - p|, delta = R + R_h - |x - p|, R* = R, the contact point on the
// halo's surface and the wall's arm 0.
std::optional<ContactGeometry> sphere_feature(const Vec3& x, double r, const Vec3& closest,
                                              double halo);

}  // namespace debris::dem
