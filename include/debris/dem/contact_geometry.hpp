#pragma once
// Contact detection for spheres: against another sphere, an infinite plane wall, and the
// features of finite walls (triangles, segments) with a halo (physics/sph-dem.md sections
// 9.1, 9.2).
#include <optional>

#include "debris/dem/contact_model.hpp"

namespace debris::dem {

// Two spheres overlap when |x_1 - x_2| < R_1 + R_2: n = (x_1 - x_2)/|x_1 - x_2|, delta =
// R_1 + R_2 - |x_1 - x_2|, the contact point midway through the overlap.
std::optional<ContactGeometry> sphere_sphere(const Vec3& x1, double r1, const Vec3& x2, double r2);

// A sphere against the plane through `point` with unit normal `normal` (towards the sphere's
// side): delta = R - (x - point) . normal; body 2 is the wall, R* = R, the contact point on
// the plane, the wall's arm 0.
std::optional<ContactGeometry> sphere_plane(const Vec3& x, double r, const Vec3& point,
                                            const Vec3& normal);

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
