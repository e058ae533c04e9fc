#pragma once
// The weakly compressible fluid's pair terms (physics/sph-dem.md section 4), each for one pair
// (i, j) with x_ij = x_i - x_j, r^2 = |x_ij|^2, grad_i W_ij = F x_ij, v_ij = v_i - v_j.
// The pair loop (fluid_forces.cpp) composes them; each is a small inline function.
#include <algorithm>

namespace debris::sph {

// Continuity: d rho_i/dt = rho_i sum_j V_j v_ij . grad_i W_ij (section 4.1); this is the
// summand V_j (v_ij . x_ij) F, multiplied by rho_i once per particle.
inline double continuity_term(double volume_j, double v_dot_x, double f) {
  return volume_j * v_dot_x * f;
}

// Density diffusion, D_i = 2 delta h c_0 sum_j psi_ij (x_ji . grad_i W_ij) / (r^2 + eta^2) V_j
// (section 4.1); with x_ji . grad_i W_ij = -F r^2 this is the summand
// psi_ij V_j (-F r^2) / (r^2 + eta^2), times 2 delta h c_0 per particle. Molteni & Colagrossi
// (2009): psi_ij = rho_j - rho_i.
inline double density_diffusion_term(double psi, double volume_j, double f, double r2,
                                     double eta2) {
  return psi * volume_j * (-f * r2) / (r2 + eta2);
}

// Fourtakas et al. (2019) hydrostatic correction: psi_ij = (rho_j - rho_i) - (rho_j^H - rho_i^H),
// rho_j^H - rho_i^H = rho_0 [(1 + rho_0 |g| (z_i - z_j)/B)^(1/gamma) - 1], linearised (the
// argument is below 1e-2 for c_0 >= 10 sqrt(g H)) to (rho_0 / c_0^2) g . x_ji =
// -(rho_0 / c_0^2) g . x_ij for any direction of g; `hydrostatic` = rho_0 / c_0^2.
inline double hydrostatic_density_difference(double hydrostatic, double g_dot_x_ij) {
  return -hydrostatic * g_dot_x_ij;
}

// Monaghan (1992) artificial viscosity Pi_ij = (-alpha c_bar mu_ij + beta mu_ij^2) / rho_bar
// for approaching pairs (v_ij . x_ij < 0), mu_ij = h v_ij . x_ij / (r^2 + eta^2) (section 4.3).
inline double artificial_viscosity(double v_dot_x, double r2, double eta2, double h, double c_bar,
                                   double rho_bar, double alpha, double beta) {
  if (v_dot_x >= 0) return 0.0;
  const double mu = h * v_dot_x / (r2 + eta2);
  return (-alpha * c_bar * mu + beta * mu * mu) / rho_bar;
}

// The same from the pair's reciprocals 1/(r^2 + eta^2) and 1/rho_bar, branch-free (mu = 0 for
// receding pairs), for the vectorised pair passes; c_sum = c_i + c_j.
inline double artificial_viscosity_of_reciprocals(double v_dot_x, double inv_d2, double inv_rho_bar,
                                                  double h, double c_sum, double alpha,
                                                  double beta) {
  const double mu = h * std::min(v_dot_x, 0.0) * inv_d2;
  return (-alpha * 0.5 * c_sum * mu + beta * mu * mu) * inv_rho_bar;
}

// Symmetric pressure term: dv_i/dt += -m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) F x_ij
// (Monaghan 1992; section 4.3); this is the factor multiplying x_ij.
inline double pressure_factor(double m_j, double p_rho2_i, double p_rho2_j, double pi_ij,
                              double f) {
  return -m_j * (p_rho2_i + p_rho2_j + pi_ij) * f;
}

// Morris et al. (1997) laminar viscosity: dv_i/dt += m_j (mu_i + mu_j)/(rho_i rho_j)
// (x_ij . grad_i W_ij)/(r^2 + eta^2) v_ij (section 4.4); the factor multiplying v_ij, with
// x_ij . grad_i W_ij = F r^2 and the pair viscosity sum mu_sum = mu_i + mu_j.
inline double morris_viscosity_factor(double m_j, double mu_sum, double rho_i, double rho_j,
                                      double f, double r2, double eta2) {
  return m_j * mu_sum / (rho_i * rho_j) * f * r2 / (r2 + eta2);
}

// The same from the pair's m_j/(rho_i rho_j) (`mass_per_rho2`) and 1/(r^2 + eta^2), for the
// pair passes, which share one reciprocal.
inline double morris_viscosity_of_reciprocals(double mass_per_rho2, double mu_sum, double f,
                                              double r2, double inv_d2) {
  return mass_per_rho2 * mu_sum * f * r2 * inv_d2;
}

}  // namespace debris::sph
