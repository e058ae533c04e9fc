// Lateral earth-pressure coefficient (physics/depth-integrated.md section 2).
#include "debris/shallow/earth_pressure.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace debris::shallow {
namespace {

// 1 - cos^2(phi_int)/cos^2(phi_bed), clamped at 0 (phi_bed = phi_int gives -4e-16).
double radicand(double phi_int, double phi_bed) {
  const double ci = std::cos(phi_int), cb = std::cos(phi_bed);
  return std::max(1.0 - (ci * ci) / (cb * cb), 0.0);
}

// 2/cos^2(phi_int) [1 + sign sqrt(radicand)] - 1 (Savage & Hutter 1989; section 2).
double k_savage_hutter(double phi_int, double phi_bed, double sign) {
  const double ci = std::cos(phi_int);
  return 2.0 / (ci * ci) * (1.0 + sign * std::sqrt(radicand(phi_int, phi_bed))) - 1.0;
}

// 1/2 [k_x + 1 + sign sqrt((k_x - 1)^2 + 4 tan^2 phi_bed)] (section 2, cross-slope).
double k_cross(double k_x, double phi_bed, double sign) {
  const double t = std::tan(phi_bed);
  return 0.5 * (k_x + 1.0 + sign * std::sqrt((k_x - 1.0) * (k_x - 1.0) + 4.0 * t * t));
}

}  // namespace

double k_active(double phi_int, double phi_bed) { return k_savage_hutter(phi_int, phi_bed, -1.0); }
double k_passive(double phi_int, double phi_bed) { return k_savage_hutter(phi_int, phi_bed, 1.0); }
double k_mid(double phi_int) {
  const double ci = std::cos(phi_int);
  return 2.0 / (ci * ci) - 1.0;
}
double k_cross_active(double k_x, double phi_bed) { return k_cross(k_x, phi_bed, -1.0); }
double k_cross_passive(double k_x, double phi_bed) { return k_cross(k_x, phi_bed, 1.0); }

EarthPressure::EarthPressure(const EarthPressureConfig& config, double phi_int, double phi_bed)
    : mode_(config.mode),
      k_const_(config.constant_value),
      k_act_(k_active(phi_int, phi_bed)),
      k_pass_(k_passive(phi_int, phi_bed)),
      k_mid_(k_mid(phi_int)),
      eps_div_(config.divergence_scale),
      speed_at_rest_(config.speed_at_rest),
      hydrostatic_at_rest_(config.hydrostatic_at_rest) {
  if (mode_ == EarthPressureMode::constant) {
    if (!(k_const_ > 0) || !std::isfinite(k_const_)) {
      throw std::invalid_argument("earth pressure: constant_value must be > 0");
    }
    k_max_ = k_const_;
  } else {
    if (!(eps_div_ > 0) || !std::isfinite(eps_div_)) {
      throw std::invalid_argument("earth pressure: divergence_scale (eps_div) must be > 0");
    }
    if (!(phi_int > 0 && phi_int < M_PI / 2)) {
      throw std::invalid_argument("earth pressure: internal_friction must lie in (0, 90) deg");
    }
    if (phi_bed > phi_int) {
      throw std::invalid_argument("earth pressure: bed_friction must not exceed internal_friction");
    }
    k_max_ = k_pass_;
  }
  if (hydrostatic_at_rest_) {
    if (!(speed_at_rest_ >= 0)) {
      throw std::invalid_argument("earth pressure: speed_at_rest must be >= 0");
    }
    k_max_ = std::max(k_max_, dry_value);
  }
}

double EarthPressure::coefficient(double div, double speed) const {
  if (hydrostatic_at_rest_ && speed < speed_at_rest_) return dry_value;  // Titan2D "no yielding"
  switch (mode_) {
    case EarthPressureMode::constant:
      return k_const_;
    case EarthPressureMode::active_passive:  // dead band |div| <= eps_div -> k_mid (section 2)
      if (div > eps_div_) return k_act_;
      if (div < -eps_div_) return k_pass_;
      return k_mid_;
    case EarthPressureMode::regularised:  // k_mid - (k_pass - k_act)/2 tanh(div/eps_div)
      return k_mid_ - 0.5 * (k_pass_ - k_act_) * std::tanh(div / eps_div_);
  }
  return k_const_;
}

double EarthPressure::max_divergence_slope() const {
  // d/d div of k_mid - (k_pass - k_act)/2 tanh(div/eps_div) is largest at div = 0.
  return mode_ == EarthPressureMode::regularised ? (k_pass_ - k_act_) / (2.0 * eps_div_) : 0.0;
}

double EarthPressure::chord_slope(double div, double speed) const {
  if (mode_ != EarthPressureMode::regularised) return 0.0;
  if (hydrostatic_at_rest_ && speed < speed_at_rest_) return 0.0;
  const double x = div / eps_div_;
  // tanh(x)/x = 1 - x^2/3 + O(x^4): 1 to round-off below |x| = 1e-8.
  const double ratio = std::abs(x) < 1e-8 ? 1.0 : std::tanh(x) / x;
  return -0.5 * (k_pass_ - k_act_) / eps_div_ * ratio;
}

}  // namespace debris::shallow
