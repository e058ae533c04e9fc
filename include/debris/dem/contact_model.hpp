#pragma once
// The default DEM contact: linear spring-dashpot normal force with its damping from the
// restitution coefficient, a Coulomb-capped tangential spring with history, and a capped
// rolling-resistance spring (physics/sph-dem.md section 9.2; Cundall & Strack 1979). Each
// sub-model is one function, composed by contact_force, as LAMMPS composes its granular
// normal, damping, tangential and rolling sub-models.
#include "debris/dem/vec3.hpp"

namespace debris::dem {

enum class NormalModel { linear, hertz };

// Constants of one contact pair (section 9.2: K = 2 K_1 K_2 / (K_1 + K_2), mu = max).
// With NormalModel::hertz (section 9.3) the stiffnesses and dampings follow from Y*, G*, R*,
// m_e and b at each overlap (hertz_constants), and the tangential history holds the force.
struct PairConstants {
  NormalModel model = NormalModel::linear;
  double normal_stiffness = 0;      // K_n (N/m)
  double normal_damping = 0;        // G_n (N s/m), from normal_damping_from_restitution
  double tangential_stiffness = 0;  // K_t (N/m)
  double friction = 0;              // mu
  double rolling_stiffness = 0;     // K_r (N/m); 0: no rolling resistance
  double rolling_friction = 1;      // eta_r: |F_r| <= eta_r mu |F_n|
  double tangential_damping = 0;    // G_t (N s/m): F_t = -K_t xi - G_t v_t, 0 by default
  // Hertz-Mindlin only: Y*, G* (Pa), R* (m), m_e (kg), b = |ln e| / sqrt(pi^2 + ln^2 e).
  double effective_young = 0, effective_shear = 0, effective_radius = 0, effective_mass = 0;
  double damping_ratio = 0;
};

// Hertz-Mindlin pair constants (section 9.3; Tsuji et al. 1992): Y* = 1/((1 - nu_1^2)/E_1 +
// (1 - nu_2^2)/E_2), G* = 1/(2 (2 - nu_1)(1 + nu_1)/E_1 + 2 (2 - nu_2)(1 + nu_2)/E_2).
PairConstants hertz_constants(double young_1, double poisson_1, double young_2, double poisson_2,
                              double effective_radius, double effective_mass, double restitution,
                              double friction);

// Where two bodies touch: unit normal n from body 2 to body 1, overlap delta > 0, the arms
// from each mass centre to the contact point, R* = R_1 R_2 / (R_1 + R_2).
struct ContactGeometry {
  Vec3 normal{};
  double overlap = 0;
  Vec3 arm_1{}, arm_2{};
  double effective_radius = 0;
};

// The velocities of both bodies (linear, angular).
struct BodyMotion {
  Vec3 velocity{}, angular_velocity{};
};

// Tangential and rolling springs, kept while the contact lasts.
struct ContactHistory {
  Vec3 tangential{};   // xi (m); Hertz-Mindlin: the elastic tangential force (N)
  Vec3 rolling{};      // xi_r (m)
  double overlap = 0;  // delta of the last update (Hertz-Mindlin unloading)
};

// Force on body 1 (body 2 gets its negative) and the torques on each.
struct ContactResult {
  Vec3 force{}, torque_1{}, torque_2{};
};

// Pair values from two bodies' own: 2 a b / (a + b), 0 when either is 0.
double harmonic_pair(double a, double b);

// G_n = 2 |ln e| sqrt(K_n m_e) / sqrt(pi^2 + ln^2 e) (section 9.2); 0 for e = 1.
double normal_damping_from_restitution(double normal_stiffness, double effective_mass,
                                       double restitution);

// F_n = max(0, K_n delta - G_n v_n) (section 9.2), or for Hertz
// max(0, (4/3) Y* sqrt(R*) delta^(3/2) - 2 sqrt(5/6) b sqrt(S_n m_e) v_n), S_n = 2 Y* sqrt(R*
// delta) (section 9.3): the magnitude along n, never attracting.
double normal_force(const PairConstants& c, double overlap, double normal_velocity);

// Linear: xi <- xi + v_t dt, after rotating xi into the current tangent plane keeping |xi|;
// F_t = -K_t xi - G_t v_t. Hertz-Mindlin: the history is the elastic force itself,
// f <- f - S_t v_t dt with S_t = 8 G* sqrt(R* delta), F_t = f - 2 sqrt(5/6) b sqrt(S_t m_e) v_t.
// While the overlap shrinks, f is first scaled by S_t(delta)/S_t(delta_old) so that unloading
// releases the stored energy f^2/(2 S_t) instead of creating it (LAMMPS' mindlin_rescale).
// Where |F_t| > mu F_n it is scaled to the Coulomb limit and the history set to match
// (sliding) (sections 9.2, 9.3).
Vec3 tangential_force(const PairConstants& c, const Vec3& normal, const Vec3& tangential_velocity,
                      double normal_force, double overlap, double previous_overlap, double dt,
                      Vec3& history);

// v_roll = R* (w_1 - w_2) x n, xi_r <- xi_r + v_roll dt (tangent-projected), F_r = -K_r xi_r
// capped at eta_r mu F_n; the moment on body 1 is R* n x F_r (section 9.2).
Vec3 rolling_moment(const PairConstants& c, const ContactGeometry& g, const BodyMotion& b1,
                    const BodyMotion& b2, double normal_force, double dt, Vec3& spring);

// The whole contact: v_rel = (v_1 + w_1 x r_1c) - (v_2 + w_2 x r_2c), the normal, tangential
// and rolling sub-models, T_1 = r_1c x F + M_r, T_2 = -(r_2c x F) - M_r. Updates `history`.
ContactResult contact_force(const PairConstants& c, const ContactGeometry& g, const BodyMotion& b1,
                            const BodyMotion& b2, double dt, ContactHistory& history);

}  // namespace debris::dem
