#pragma once
// Subcell finite-volume blending of the SMPM (after Hennemann, Rueda-Ramirez, Hindenlang &
// Gassner 2021, J. Comput. Phys. 426:109935, sections 3-4): in a troubled subdomain
//   dQ/dt = (1 - alpha) L_SMPM(Q) + alpha L_FV(Q),
// L_FV a finite-volume scheme on the (N+1)^2 LGL subcells. Subcell i spans the weight w_i of
// [-1, 1] (its faces at -1 + w_0 + ... + w_{i-1}); neighbouring subcells are coupled by the
// HLLC flux of section 5 between minmod-limited linear reconstructions of h, u, v (second
// order), and the subdomain's faces carry the same numerical fluxes as the SMPM penalties. Both
// parts change sum_ij w_i w_j Q_ij only through those face fluxes, so the blend conserves mass
// for every alpha. The solver raises alpha in each sub-step as far as every depth needs to stay
// >= 0 (after Rueda-Ramirez & Gassner 2021, arXiv:2102.06017), and does not filter a blended
// subdomain; the mean-preserving limiter stays behind both as the backstop.
#include <Eigen/Core>

#include "debris/shallow/config.hpp"
#include "debris/shallow/equations.hpp"
#include "debris/shallow/smpm/lgl.hpp"

namespace debris::shallow::smpm {

// One subdomain's node arrays ((N+1)^2 values each, i fastest) as the subcell scheme reads them.
struct SubdomainNodes {
  int n1 = 0;  // N + 1
  const double *h = nullptr, *hu = nullptr, *hv = nullptr;
  const double *u = nullptr, *v = nullptr;  // velocities (0 where dry)
  const double *k = nullptr, *g_z = nullptr, *g_x = nullptr;
};

// L_FV of one subdomain, source g_x h included (section 4.1): subcell (i, j) changes by
// -(2/L_x) (F_out,east + F_out,west) / w_i - (2/L_y) (G_out,north + G_out,south) / w_j + S, the
// fluxes along each subcell face's outward normal. face_flux[f (N+1) + t] is the numerical flux
// along the outward normal at node t of face f (0 west, 1 east, 2 south, 3 north), as the face
// penalties computed it. sx = 2/L_x, sy = 2/L_y. Writes (N+1)^2 values to each rate array.
void subcell_rates(const SubdomainNodes& q, const LglBasis& basis, double sx, double sy,
                   double beta, double h_dry, const Flux* face_flux, double* rate_h,
                   double* rate_hu, double* rate_hv);

// The blending factor of one subdomain from its depth h: alpha = 1 where the subdomain holds a
// wet/dry front (some node below h_dry, some at or above), 0 where it is dry, and elsewhere the
// modal sensor's value. The sensor is the shock filter's (after Persson & Peraire 2006;
// shock_filter.hpp, at its default threshold s0 = -3 and width kappa = 1): s, the log10 share of
// the modes from N/2 up in the L2 norm of h, ramped from 0 at s0 - kappa to 1 at s0 + kappa,
// capped at max_blend. A smooth
// wet field gives 0: the top modes of a resolved field are tiny. The solver evaluates the
// sensor once per step (it costs a quarter of a right-hand side) and the front test in every
// sub-step.
class SubcellIndicator {
 public:
  SubcellIndicator(const LglBasis& basis, double h_dry, double max_blend);
  double sensor(const double* h) const;
  double blending_factor(const double* h, double sensor) const;

 private:
  int order_;
  double h_dry_, max_blend_;
  ShockFilterConfig sensor_settings_;  // the shock filter's defaults: s0 and kappa
  Eigen::MatrixXd projection_;
};

}  // namespace debris::shallow::smpm
