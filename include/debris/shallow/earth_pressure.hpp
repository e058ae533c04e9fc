#pragma once
// Lateral earth-pressure coefficient k (physics/depth-integrated.md section 2).
#include "debris/shallow/config.hpp"

namespace debris::shallow {

// Savage & Hutter (1989) active / passive coefficients; radicand clamped at 0 (section 2).
double k_active(double phi_int, double phi_bed);
double k_passive(double phi_int, double phi_bed);
// (k_act + k_pass) / 2 = 2 / cos^2(phi_int) - 1 (section 2, exact).
double k_mid(double phi_int);
// Cross-slope k_y,act/pass = 1/2 [k_x + 1 -/+ sqrt((k_x - 1)^2 + 4 tan^2 phi_bed)] (section 2).
double k_cross_active(double k_x, double phi_bed);
double k_cross_passive(double k_x, double phi_bed);

// The coefficient model of a run: constant, active/passive switch with a dead band, or the
// tanh-regularised switch (isotropic: k_x = k_y = k(div)).
class EarthPressure {
 public:
  // Throws std::invalid_argument for a bad configuration (eps_div <= 0 with a switching mode,
  // phi_bed > phi_int with a switching mode, k_const <= 0).
  EarthPressure(const EarthPressureConfig& config, double phi_int, double phi_bed);

  // k of a wet node with velocity divergence div (1/s) and speed |u| (m/s).
  double coefficient(double div, double speed) const;
  // Dry nodes (h < h_dry) take k = 1 (section 2).
  static constexpr double dry_value = 1.0;
  // Largest k the model can produce at a wet node, for the time step (section 4.3 / 5).
  double k_max() const { return k_max_; }
  // Largest |dk/d div| (s): (k_pass - k_act) / (2 eps_div) for the regularised form, else 0.
  // k then depends smoothly on velocity gradients, which acts as a viscosity in the momentum
  // equations and limits an explicit time step (see FiniteVolumeSolver::stable_time_step).
  double max_divergence_slope() const;
  // (k(div) - k(0)) / div (s) of a wet node, the chord from div = 0: for the regularised form
  // -(k_pass - k_act)/(2 eps_div) tanh(x)/x, x = div/eps_div (its tangent at 0 as x -> 0),
  // where it is not held at rest; else 0. It stays > 0 in magnitude where tanh saturates,
  // where the tangent dk/d div vanishes.
  double chord_slope(double div, double speed) const;

  double active() const { return k_act_; }
  double passive() const { return k_pass_; }
  double mid() const { return k_mid_; }
  EarthPressureMode mode() const { return mode_; }

 private:
  EarthPressureMode mode_;
  double k_const_, k_act_, k_pass_, k_mid_, eps_div_, speed_at_rest_;
  bool hydrostatic_at_rest_;
  double k_max_;
};

}  // namespace debris::shallow
