#pragma once
// DEM plates as walls (physics/sph-dem.md sections 5 and 10.3): a plane bounds the fluid through
// a virtual particle at the closest surface point, with no boundary markers. Fluid particle i at
// distance d < 2h from the plate sees a virtual particle at x_s = x_i - d n with the extrapolated
// pressure p_s = p_i + rho_i (g - a_s) . (x_s - x_i) and rho_s from the inverse EOS. A single
// image misses most of the kernel-weighted wall integral, so its pair terms are replaced by sums
// over what Adami's markers would be (section 5): layers at depths z'_m = (m + 1/2) dx behind
// the surface, each integrated over its plane (the derived normalisation of section 10.3). At
// zeta = d + z' from x_i, the plane integrals are int grad_i W dA = -2 pi zeta W(zeta) n and
// int F w dA = 2 pi int_zeta^2h F w r dr, w = r^2/(r^2 + eta^2). With the markers' fields:
//  - pressure p(z') = p_s + rho_i |g . n| z' (section 5):
//    sum_k V_k grad_i W_ik -> -P(d) n, P(d) = sum_m dx 2 pi zeta_m W(zeta_m), and
//    sum_k V_k z'_k grad_i W_ik -> -M(d) n, M(d) = sum_m dx z'_m 2 pi zeta_m W(zeta_m);
//  - velocity extended linearly to the wall's and beyond it, v_k = v_s - (v_i - v_s) z'/d
//    (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214, their boundary particles):
//    sum_k V_k F_ik w_ik v_ik -> (v_i - v_s) Q(d)/d, Q(d) = sum_m dx zeta_m 2 pi int F w r dr.
// The layers continue the fluid's lattice along the normal, so that a lattice of fluid at rest
// is in balance against the plate as against markers: with the continuum integral instead, the
// first layer's pressure force was 4% off its fluid neighbours' at h/dx = 1.5 and the column
// settled into a lasting oscillation of 6% of its weight (measured). The fluid of uniform
// pressure p loads the plate with p per unit area, and a linear shear gamma gives the wall shear
// mu gamma and no force inside, to the lattice's own accuracy.
// A penalty backstop (section 10.1.4), K = 0.1 m_min/dt^2 with dt the acoustic limit, pushes
// particles closer than dx/4. Section 10.1.4 says dx/2, but the fluid's first layer rests at
// dx/2 and sinks a little under its column's weight, so that at dx/2 the spring carried 3-7% of
// a still column's load (measured); at dx/4 it carries none.
#include <array>
#include <cstdint>
#include <vector>

#include "debris/sph/equation_of_state.hpp"
#include "debris/sph/fluid_forces.hpp"
#include "debris/sph/kernels.hpp"
#include "debris/sph/particles.hpp"

namespace debris::sph {

// P(d), M(d) and Q(d) above for a kernel, smoothing length and particle spacing dx; the
// integral int_zeta^2h F w r dr tabulated once (cumulative 4-point Gauss-Legendre quadrature on
// 2048 intervals; linear interpolation).
class PlateIntegrals {
 public:
  struct Terms {
    double pressure = 0, moment = 0, viscous = 0;  // P (1/m), M (1), Q (1/m^2, negative)
  };
  PlateIntegrals() = default;
  PlateIntegrals(KernelType kernel, double h, double spacing);
  Terms at(double d) const;

 private:
  double kernel_value(double r) const;
  double radial_viscous(double zeta) const;  // int_zeta^2h F w r dr
  KernelType kernel_ = KernelType::wendland_c2;
  double h_ = 0, spacing_ = 0, step_ = 0;
  std::vector<double> table_;
};

// The plates' loads of one evaluation: per plate the force of the fluid on it (N), and the part
// of the loads that the penalty backstop carried (N, summed magnitudes; section 10.1.4).
struct PlateLoads {
  std::vector<std::array<double, 3>> force;
  double backstop = 0, total = 0;
};

// Adds every plate's terms to ax, ay, az and density_rate of the fluid particles within 2h of it
// (pressure, artificial and laminar viscosity, continuity; no density diffusion), and sets the
// plates' loads: each the exact reaction -sum_i m_i a_i of its terms, summed in fixed blocks of
// particles, so that it does not depend on the thread count. `dt` sets the backstop's stiffness.
void add_plate_forces(ParticleSet& fluid, const std::vector<Plate>& plates,
                      const PlateIntegrals& integrals, const FluidForceParameters& p,
                      const TaitEquation& eos, double spacing, double dt, PlateLoads& loads);

// Signed distance of (x, y, z) from the plate along its normal (negative behind it).
inline double plate_distance(const Plate& plate, double x, double y, double z) {
  return (x - plate.point[0]) * plate.normal[0] + (y - plate.point[1]) * plate.normal[1] +
         (z - plate.point[2]) * plate.normal[2];
}

}  // namespace debris::sph
