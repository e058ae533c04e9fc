#pragma once
// Face penalties of the SMPM: Rusanov numerical flux and wall / outflow ghost states
// (physics/depth-integrated.md section 4.2). Header-only: these run per face node.
#include <algorithm>

#include "debris/shallow/config.hpp"
#include "debris/shallow/equations.hpp"

namespace debris::shallow::smpm {

enum class Axis { x, y };

// One node's state as a face sees it: conserved variables, the velocity (0 where dry),
// its own earth-pressure coefficient and g_z.
struct NodeState {
  double h = 0, hu = 0, hv = 0;
  double u = 0, v = 0;
  double k = 1, g_z = 0;
};

// The physical flux along the axis, F(q) or G(q) (section 1).
inline Flux axis_flux(const NodeState& q, Axis axis, double beta) {
  return axis == Axis::x ? flux_x(q.h, q.u, q.v, beta, q.k, q.g_z)
                         : flux_y(q.h, q.u, q.v, beta, q.k, q.g_z);
}

// Ghost state behind a boundary face normal to `axis` (section 4.2; ghost k = wall node's k):
// slip (h, m - 2 (m.n) n), no-slip (h, -m), outflow q+ = q-.
inline NodeState ghost_state(NodeState q, BoundaryType type, Axis axis) {
  if (type == BoundaryType::outflow) return q;
  double& m_n = axis == Axis::x ? q.hu : q.hv;
  double& u_n = axis == Axis::x ? q.u : q.v;
  m_n = -m_n;
  u_n = -u_n;
  if (type == BoundaryType::no_slip_wall) {
    double& m_t = axis == Axis::x ? q.hv : q.hu;
    double& u_t = axis == Axis::x ? q.v : q.u;
    m_t = -m_t;
    u_t = -u_t;
  }
  return q;
}

// Rusanov flux along the outward normal n = +-1 of a face normal to `axis` (section 4.2):
// F*_n = 1/2 n (F(q-) + F(q+)) - 1/2 lambda_max (q+ - q-), lambda_max over both sides;
// f_in, f_out are the physical fluxes axis_flux of the two states.
// With the no-slip ghost its tangential part carries the wall drag lambda_max h u_t.
[[gnu::always_inline]] inline Flux rusanov_flux(const NodeState& in, const Flux& f_in,
                                                const NodeState& out, const Flux& f_out, double n,
                                                Axis axis, double beta) {
  const double un_in = axis == Axis::x ? in.u : in.v;
  const double un_out = axis == Axis::x ? out.u : out.v;
  const double lambda = std::max(lambda_max(un_in, in.h, beta, in.k, in.g_z),
                                 lambda_max(un_out, out.h, beta, out.k, out.g_z));
  const double half_n = 0.5 * n, half_lambda = 0.5 * lambda;
  return {half_n * (f_in.h + f_out.h) - half_lambda * (out.h - in.h),
          half_n * (f_in.hu + f_out.hu) - half_lambda * (out.hu - in.hu),
          half_n * (f_in.hv + f_out.hv) - half_lambda * (out.hv - in.hv)};
}
inline Flux rusanov_flux(const NodeState& in, const NodeState& out, double n, Axis axis,
                         double beta) {
  return rusanov_flux(in, axis_flux(in, axis, beta), out, axis_flux(out, axis, beta), n, axis,
                      beta);
}

// P = -tau [F*_n - n F_n(q-)], tau = (2/L_n)/w_0 (section 4.2): strong-form DGSEM, conservative.
inline Flux face_penalty(const Flux& numerical, const Flux& own, double n, double tau) {
  return {-tau * (numerical.h - n * own.h), -tau * (numerical.hu - n * own.hu),
          -tau * (numerical.hv - n * own.hv)};
}

// The numerical flux at a face node whose outer state is `out` (a neighbour's coincident node)
// or, at a boundary, the ghost of `in`; a wall's mass flux is exactly zero (section 4.2).
inline Flux boundary_flux(const NodeState& in, const Flux& f_in, BoundaryType type, double n,
                          Axis axis, double beta) {
  const NodeState ghost = ghost_state(in, type, axis);
  Flux f = rusanov_flux(in, f_in, ghost, axis_flux(ghost, axis, beta), n, axis, beta);
  if (type != BoundaryType::outflow) f.h = 0.0;  // walls carry no mass
  return f;
}
inline Flux boundary_flux(const NodeState& in, BoundaryType type, double n, Axis axis,
                          double beta) {
  return boundary_flux(in, axis_flux(in, axis, beta), type, n, axis, beta);
}

}  // namespace debris::shallow::smpm
