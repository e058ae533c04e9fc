#pragma once
// Contact detection for spheres: against another sphere and against an infinite plane wall
// (physics/sph-dem.md sections 9.1, 9.2).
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

}  // namespace debris::dem
