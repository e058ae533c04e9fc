#pragma once
// HLLC numerical flux for the Savage–Hutter equations with dry-bed wave speeds, the momentum
// correction factor beta and a per-side earth-pressure coefficient
// (physics/depth-integrated.md section 5; Toro 2001, sqrt(g h) -> sqrt(k g_z h)).
#include "debris/shallow/equations.hpp"

namespace debris::shallow::fv {

// One side of a face: reconstructed depth, velocity and that side's k.
struct FaceState {
  double h = 0;
  double u = 0;
  double v = 0;
  double k = 1;
};

// Parameters shared by both sides of a face: g_z at the face, beta, the dry threshold.
struct FaceParams {
  double g_z = 9.81;
  double beta = 1.0;
  double h_dry = 0.0;
};

// x-direction HLLC flux; both sides dry gives 0; F(q, q) = F(q) for a wet q.
Flux hllc_flux_x(const FaceState& left, const FaceState& right, const FaceParams& p);
// y-direction: swap (u, v), use k_y, swap the momentum components back.
Flux hllc_flux_y(const FaceState& left, const FaceState& right, const FaceParams& p);
// HLL flux (all three components from the two-wave state), same speeds as hllc_flux_x; the
// transverse part is used at no-slip walls, where it acts as a drag S h u_t.
Flux hll_flux_x(const FaceState& left, const FaceState& right, const FaceParams& p);
Flux hll_flux_y(const FaceState& left, const FaceState& right, const FaceParams& p);

}  // namespace debris::shallow::fv
