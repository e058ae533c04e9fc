#pragma once
// Tait equation of state (Cole 1948; Monaghan 1994, J. Comput. Phys. 110:399;
// physics/sph-dem.md section 4.2).
#include <cmath>

namespace debris::sph {

class TaitEquation {
 public:
  // rho_0 (kg/m^3), c_0 (m/s), gamma (7 for water), background pressure p_0 (Pa).
  TaitEquation(double reference_density, double sound_speed, double gamma = 7.0,
               double background_pressure = 0.0)
      : rho0_(reference_density),
        c0_(sound_speed),
        gamma_(gamma),
        p0_(background_pressure),
        b_(reference_density * sound_speed * sound_speed / gamma) {}

  double reference_density() const { return rho0_; }
  double reference_sound_speed() const { return c0_; }
  // p = B [(rho/rho_0)^gamma - 1] + p_0, B = rho_0 c_0^2 / gamma (section 4.2).
  double pressure(double rho) const { return b_ * (power(rho / rho0_) - 1.0) + p0_; }
  // c = c_0 (rho/rho_0)^((gamma - 1)/2) (section 4.2).
  double sound_speed(double rho) const {
    const double ratio = rho / rho0_;
    if (gamma_ == 7.0) return c0_ * (ratio * ratio * ratio);  // (gamma - 1)/2 = 3
    return c0_ * std::pow(ratio, 0.5 * (gamma_ - 1.0));
  }
  // rho = rho_0 [(p - p_0) gamma / (rho_0 c_0^2) + 1]^(1/gamma), for the markers (section 4.2);
  // pressures below the tension limit -B give the density floor 0.
  double density(double p) const {
    const double base = (p - p0_) / b_ + 1.0;
    return base > 0 ? rho0_ * std::pow(base, 1.0 / gamma_) : 0.0;
  }

 private:
  double power(double ratio) const {
    if (gamma_ == 7.0) {
      const double r2 = ratio * ratio, r3 = r2 * ratio;
      return r3 * r3 * ratio;
    }
    return std::pow(ratio, gamma_);
  }
  double rho0_, c0_, gamma_, p0_, b_;
};

}  // namespace debris::sph
