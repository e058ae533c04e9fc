// HLLC flux with dry-bed speeds (physics/depth-integrated.md section 5; Toro 2001).
#include "debris/shallow/fv/hllc.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace debris::shallow::fv {
namespace {

// A face side with dry sides flattened to h = u = v = c = 0 (section 5).
struct Side {
  double h, u, v, k, c;
  bool dry;
};

Side make_side(const FaceState& s, const FaceParams& p) {
  if (!(s.h >= p.h_dry) || s.h <= 0) return {0, 0, 0, s.k, 0, true};
  return {s.h, s.u, s.v, s.k, std::sqrt(s.k * p.g_z * s.h), false};
}

struct WaveSpeeds {
  double left, right;
};

// Two-rarefaction estimates u*, c* (beta = 1 form) and dry-bed speeds u -/+ 2c (section 5).
WaveSpeeds wave_speeds(const Side& l, const Side& r, const FaceParams& p) {
  const double u_star = 0.5 * (l.u + r.u) + l.c - r.c;
  const double c_star = 0.5 * (l.c + r.c) + 0.25 * (l.u - r.u);
  const double s_left =
      l.dry ? r.u - 2.0 * r.c
            : std::min(p.beta * l.u - celerity(l.u, l.h, p.beta, l.k, p.g_z), u_star - c_star);
  const double s_right =
      r.dry ? l.u + 2.0 * l.c
            : std::max(p.beta * r.u + celerity(r.u, r.h, p.beta, r.k, p.g_z), u_star + c_star);
  return {s_left, s_right};
}

Flux side_flux(const Side& s, const FaceParams& p) {
  return flux_x(s.h, s.u, s.v, p.beta, s.k, p.g_z);
}

// (S_R F_L - S_L F_R + S_L S_R (q_R - q_L)) / (S_R - S_L), one component.
double hll_component(double f_l, double f_r, double q_l, double q_r, const WaveSpeeds& s) {
  return (s.right * f_l - s.left * f_r + s.left * s.right * (q_r - q_l)) / (s.right - s.left);
}

// Contact speed S* from the mass equation (section 5); the sign picks the upwind v.
double contact_speed(const Side& l, const Side& r, const WaveSpeeds& s, double mass_flux) {
  const double den = r.h * (r.u - s.right) - l.h * (l.u - s.left);
  if (den == 0) return mass_flux;  // degenerate (g_z = 0 or k = 0): upwind by the mass flux
  return (s.left * r.h * (r.u - s.right) - s.right * l.h * (l.u - s.left)) / den;
}

enum class Transverse { contact, hll };

template <Transverse T>
Flux riemann_x(const FaceState& left, const FaceState& right, const FaceParams& p) {
  const Side l = make_side(left, p), r = make_side(right, p);
  if (l.dry && r.dry) return {};
  const WaveSpeeds s = wave_speeds(l, r, p);
  const Flux f_l = side_flux(l, p);
  if (s.left >= 0) return f_l;
  const Flux f_r = side_flux(r, p);
  if (s.right <= 0) return f_r;
  Flux f;
  // Between two static states the mass flux is zero: HLL's diffusion S_L S_R (h_R - h_L) would
  // otherwise make friction-held deposits creep; a state that yields gains momentum from the
  // pressure flux and moves from the next stage on (physics/depth-integrated.md 7.4).
  const bool at_rest = l.u == 0 && r.u == 0 && l.v == 0 && r.v == 0;
  f.h = at_rest ? 0.0 : hll_component(f_l.h, f_r.h, l.h, r.h, s);
  f.hu = hll_component(f_l.hu, f_r.hu, l.h * l.u, r.h * r.u, s);
  if constexpr (T == Transverse::contact) {
    // beta F_h^HLL v_upwind keeps F(q, q) = F(q) for beta != 1 (section 5).
    f.hv = p.beta * f.h * (contact_speed(l, r, s, f.h) >= 0 ? l.v : r.v);
  } else {
    f.hv = hll_component(f_l.hv, f_r.hv, l.h * l.v, r.h * r.v, s);
  }
  return f;
}

// The y flux is the x flux of the states with (u, v) swapped, momentum swapped back.
FaceState swapped(const FaceState& s) { return {s.h, s.v, s.u, s.k}; }
Flux swapped(const Flux& f) { return {f.h, f.hv, f.hu}; }

}  // namespace

Flux hllc_flux_x(const FaceState& left, const FaceState& right, const FaceParams& p) {
  return riemann_x<Transverse::contact>(left, right, p);
}
Flux hllc_flux_y(const FaceState& left, const FaceState& right, const FaceParams& p) {
  return swapped(riemann_x<Transverse::contact>(swapped(left), swapped(right), p));
}
Flux hll_flux_x(const FaceState& left, const FaceState& right, const FaceParams& p) {
  return riemann_x<Transverse::hll>(left, right, p);
}
Flux hll_flux_y(const FaceState& left, const FaceState& right, const FaceParams& p) {
  return swapped(riemann_x<Transverse::hll>(swapped(left), swapped(right), p));
}

}  // namespace debris::shallow::fv
