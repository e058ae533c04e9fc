#pragma once
// SPH smoothing kernels in 3D with support 2h (physics/sph-dem.md section 3).
// Each kernel gives W(r) and F(r) = (1/r) dW/dr, so that grad_i W_ij = F(r_ij) x_ij.
#include <cmath>
#include <numbers>

namespace debris::sph {

enum class KernelType { wendland_c2, cubic_spline };

// Wendland C2 (Wendland 1995, Adv. Comput. Math. 4:389): W = a (1 - q/2)^4 (2q + 1), q <= 2,
// a = 21 / (16 pi h^3); F = -(5 a / h^2) (1 - q/2)^3.
class WendlandC2 {
 public:
  static constexpr double support_factor = 2.0;
  explicit WendlandC2(double h)
      : inv_h_(1.0 / h),
        alpha_(21.0 / (16.0 * std::numbers::pi * h * h * h)),
        f_scale_(-5.0 * alpha_ / (h * h)) {}
  double value(double r) const {
    const double q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q, t2 = t * t;
    return alpha_ * t2 * t2 * (2.0 * q + 1.0);
  }
  // Inside the support only (r < 2h): the pair loop has already tested it.
  double gradient_factor(double r) const {
    const double t = 1.0 - 0.5 * r * inv_h_;
    return f_scale_ * t * t * t;
  }

 private:
  double inv_h_, alpha_, f_scale_;
};

// Cubic spline M4 (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543), sigma = 1/(pi h^3):
// W = sigma (1 - 1.5 q^2 + 0.75 q^3) for q < 1, sigma 0.25 (2 - q)^3 for 1 <= q < 2;
// F = sigma (-3 q + 2.25 q^2) / (q h^2) for q < 1, -0.75 sigma (2 - q)^2 / (q h^2) beyond.
class CubicSpline {
 public:
  static constexpr double support_factor = 2.0;
  explicit CubicSpline(double h)
      : inv_h_(1.0 / h), sigma_(1.0 / (std::numbers::pi * h * h * h)), inv_h2_(1.0 / (h * h)) {}
  double value(double r) const {
    const double q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    if (q < 1.0) return sigma_ * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    const double t = 2.0 - q;
    return sigma_ * 0.25 * t * t * t;
  }
  double gradient_factor(double r) const {
    const double q = r * inv_h_;
    if (q < 1.0) return sigma_ * (-3.0 + 2.25 * q) * inv_h2_;  // (-3q + 2.25q^2)/q, finite at 0
    const double t = 2.0 - q;
    return -0.75 * sigma_ * t * t * inv_h2_ / q;
  }

 private:
  double inv_h_, sigma_, inv_h2_;
};

}  // namespace debris::sph
