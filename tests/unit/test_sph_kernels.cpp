// SPH kernels, Tait equation of state and fluid pair terms (physics/sph-dem.md sections 1.3
// defect 1, 3, 4.1-4.4).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "debris/sph/equation_of_state.hpp"
#include "debris/sph/fluid_terms.hpp"
#include "debris/sph/kernels.hpp"

namespace {
using namespace debris::sph;

constexpr double kPi = std::numbers::pi;
const double kSmoothingLengths[] = {1e-3, 0.013, 0.1, 1.0, 3.7};

// 5-point Gauss-Legendre on [-1, 1].
constexpr std::array<double, 5> kGaussNodes = {-0.9061798459386640, -0.5384693101056831, 0.0,
                                               0.5384693101056831, 0.9061798459386640};
constexpr std::array<double, 5> kGaussWeights = {0.2369268850561891, 0.4786286704993665,
                                                 0.5688888888888889, 0.4786286704993665,
                                                 0.2369268850561891};

// The 3D integral of W over its support, int_0^{2h} 4 pi r^2 W(r) dr, by composite Gauss-Legendre
// on panels of h/64 (h is a panel boundary: the cubic spline's pieces are integrated exactly).
template <typename Kernel>
double volume_integral(const Kernel& w, double h) {
  const int panels = 128;
  const double width = 2.0 * h / panels;
  double sum = 0;
  for (int p = 0; p < panels; ++p) {
    const double mid = (p + 0.5) * width;
    for (int g = 0; g < 5; ++g) {
      const double r = mid + 0.5 * width * kGaussNodes[g];
      sum += kGaussWeights[g] * 0.5 * width * 4.0 * kPi * r * r * w.value(r);
    }
  }
  return sum;
}

// dW/dr by the fourth-order central difference with step e.
template <typename Kernel>
double derivative(const Kernel& w, double r, double e) {
  return (-w.value(r + 2 * e) + 8 * w.value(r + e) - 8 * w.value(r - e) + w.value(r - 2 * e)) /
         (12 * e);
}

template <typename Kernel>
class SphKernel : public ::testing::Test {};

using Kernels = ::testing::Types<WendlandC2, CubicSpline>;
TYPED_TEST_SUITE(SphKernel, Kernels);

TYPED_TEST(SphKernel, SupportIsTwoH) { EXPECT_EQ(TypeParam::support_factor, 2.0); }

TYPED_TEST(SphKernel, IntegratesToOneOverItsSupport) {
  for (double h : kSmoothingLengths) {
    const TypeParam w(h);
    EXPECT_NEAR(volume_integral(w, h), 1.0, 1e-6) << "h = " << h;
  }
}

TYPED_TEST(SphKernel, IsNonNegativeMonotoneAndZeroFromTwoH) {
  for (double h : kSmoothingLengths) {
    const TypeParam w(h);
    EXPECT_GT(w.value(0.0), 0.0);
    // At r = 2h, q = r (1/h) may round to just below 2: zero up to (round-off)^3.
    EXPECT_LE(w.value(2.0 * h), 1e-40 * w.value(0.0)) << "h = " << h;
    EXPECT_GE(w.value(2.0 * h), 0.0);
    EXPECT_EQ(w.value(2.0 * h * (1 + 1e-12)), 0.0);
    EXPECT_EQ(w.value(3.0 * h), 0.0);
    EXPECT_EQ(w.value(1e6 * h), 0.0);
    double previous = w.value(0.0);
    const int n = 2000;
    for (int k = 1; k < n; ++k) {
      const double r = 2.0 * h * k / n;
      const double v = w.value(r);
      ASSERT_GT(v, 0.0) << "h = " << h << " r/h = " << r / h;
      ASSERT_LT(v, previous) << "h = " << h << " r/h = " << r / h;  // strictly decreasing
      previous = v;
    }
    // Continuous at the edge of the support: the last sample is close to 0.
    EXPECT_LT(w.value(2.0 * h * (1 - 1e-4)), 1e-10 * w.value(0.0));
  }
}

TYPED_TEST(SphKernel, GradientFactorTimesRIsDWdr) {
  for (double h : kSmoothingLengths) {
    const TypeParam w(h);
    double max_slope = 0;
    for (int k = 1; k < 400; ++k)
      max_slope = std::max(max_slope, -derivative(w, 0.005 * k * h, 1e-5 * h));
    ASSERT_GT(max_slope, 0.0);
    for (int k = 1; k < 400; ++k) {
      const double q = 0.005 * k + 0.0012345;  // (0, 2), never exactly on q = 1
      const double r = q * h;
      // The step stays clear of the breakpoints q = 0, 1 (cubic spline) and 2.
      const double clearance = std::min({q, std::abs(q - 1.0), 2.0 - q});
      const double e = std::min(1e-3, 0.1 * clearance) * h;
      const double fd = derivative(w, r, e);
      const double analytic = w.gradient_factor(r) * r;
      EXPECT_NEAR(analytic, fd, 1e-6 * std::max(std::abs(fd), 1e-3 * max_slope))
          << "h = " << h << " q = " << q;
      EXPECT_LE(w.gradient_factor(r), 0.0) << "q = " << q;  // W decreasing: F <= 0
    }
  }
}

TYPED_TEST(SphKernel, PairGradientIsTheGradientOfWAndAntisymmetric) {
  // grad_i W(|x_i - x_j|) = F(r) x_ij: checked against a finite-difference gradient with
  // respect to x_i, and grad_j W_ji = F(r) x_ji = -grad_i W_ij (W depends on r only).
  const double h = 0.07;
  const TypeParam w(h);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-1.2 * h, 1.2 * h);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const std::array<double, 3> xi = {u(rng), u(rng), u(rng)}, xj = {u(rng), u(rng), u(rng)};
    const std::array<double, 3> xij = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
    const double r = std::sqrt(xij[0] * xij[0] + xij[1] * xij[1] + xij[2] * xij[2]);
    if (r > 1.95 * h || r < 0.05 * h || std::abs(r - h) < 0.05 * h) continue;
    ++checked;
    const double f = w.gradient_factor(r);
    for (int a = 0; a < 3; ++a) {
      const double e = 1e-4 * h;
      auto at = [&](double s) {
        std::array<double, 3> d = xij;
        d[a] += s;
        return w.value(std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
      };
      const double fd = (-at(2 * e) + 8 * at(e) - 8 * at(-e) + at(-2 * e)) / (12 * e);
      EXPECT_NEAR(f * xij[a], fd, 1e-6 * std::abs(f) * r) << "axis " << a;
      // Swapping i and j: same r, same W, opposite gradient.
      EXPECT_EQ(w.gradient_factor(r) * (-xij[a]), -(f * xij[a]));
    }
    EXPECT_EQ(w.value(r), w.value(std::sqrt(xij[0] * xij[0] + xij[1] * xij[1] + xij[2] * xij[2])));
  }
  EXPECT_GT(checked, 50);
}

TYPED_TEST(SphKernel, GradientFactorIsFiniteAsRGoesToZero) {
  for (double h : kSmoothingLengths) {
    const TypeParam w(h);
    const double f0 = w.gradient_factor(0.0);
    EXPECT_TRUE(std::isfinite(f0)) << "h = " << h;
    EXPECT_LT(f0, 0.0);
    EXPECT_NEAR(w.gradient_factor(1e-9 * h), f0, 1e-7 * std::abs(f0));
    EXPECT_NEAR(w.gradient_factor(1e-3 * h), f0, 1e-2 * std::abs(f0));
  }
}

TEST(SphWendlandC2, NormalisationConstantIs21Over16PiH3) {
  // Section 1.3, defect 1: the dissertation code used 7/(8 pi h^3), low by 2/3.
  for (double h : kSmoothingLengths) {
    const WendlandC2 w(h);
    const double alpha = 21.0 / (16.0 * kPi * h * h * h);
    EXPECT_NEAR(w.value(0.0), alpha, 1e-14 * alpha) << "h = " << h;  // W(0) = alpha
    EXPECT_NEAR(w.value(0.0) * h * h * h, 0.41778, 1e-5);
    const double defective = 7.0 / (8.0 * kPi * h * h * h);
    EXPECT_GT(std::abs(w.value(0.0) - defective), 0.3 * defective);
    // The closed forms of section 3 at q = 1: W = alpha (1/2)^4 3, F = -(5 alpha/h^2)(1/2)^3.
    EXPECT_NEAR(w.value(h), alpha * 3.0 / 16.0, 1e-14 * alpha);
    EXPECT_NEAR(w.gradient_factor(h), -5.0 * alpha / (h * h) / 8.0, 1e-13 * alpha / (h * h));
    EXPECT_NEAR(w.gradient_factor(0.0), -5.0 * alpha / (h * h), 1e-13 * alpha / (h * h));
  }
}

TEST(SphCubicSpline, ClosedFormsAndContinuityAtQEqualsOne) {
  for (double h : kSmoothingLengths) {
    const CubicSpline w(h);
    const double sigma = 1.0 / (kPi * h * h * h), fs = sigma / (h * h);
    EXPECT_NEAR(w.value(0.0), sigma, 1e-14 * sigma);
    EXPECT_NEAR(w.value(h), 0.25 * sigma, 1e-14 * sigma);
    EXPECT_NEAR(w.value(0.5 * h), sigma * (1 - 1.5 * 0.25 + 0.75 * 0.125), 1e-14 * sigma);
    EXPECT_NEAR(w.value(1.5 * h), sigma * 0.25 * 0.125, 1e-14 * sigma);
    EXPECT_NEAR(w.gradient_factor(0.0), -3.0 * fs, 1e-13 * fs);
    EXPECT_NEAR(w.gradient_factor(h), -0.75 * fs, 1e-13 * fs);
    EXPECT_NEAR(w.gradient_factor(1.5 * h), -0.75 * fs * 0.25 / 1.5, 1e-13 * fs);
    // Both pieces meet at q = 1: value, and F = (1/r) dW/dr (W is C2 there).
    const double below = h * (1 - 1e-10), above = h * (1 + 1e-10);
    EXPECT_TRUE(std::isfinite(w.gradient_factor(below)));
    EXPECT_TRUE(std::isfinite(w.gradient_factor(above)));
    EXPECT_NEAR(w.gradient_factor(below), w.gradient_factor(above), 1e-8 * fs);
    EXPECT_NEAR(w.value(below), w.value(above), 1e-8 * sigma);
  }
}

// ---- Tait equation of state (section 4.2) ---------------------------------------------------

TEST(SphTaitEquation, ReferenceStateAndStiffness) {
  for (double p0 : {0.0, 1234.5}) {
    const double rho0 = 998.2, c0 = 31.3;
    const TaitEquation eos(rho0, c0, 7.0, p0);
    EXPECT_EQ(eos.reference_density(), rho0);
    EXPECT_EQ(eos.reference_sound_speed(), c0);
    EXPECT_NEAR(eos.pressure(rho0), p0, 1e-9);
    EXPECT_NEAR(eos.sound_speed(rho0), c0, 1e-12 * c0);
    EXPECT_NEAR(eos.density(p0), rho0, 1e-12 * rho0);
    // p(2 rho_0) - p_0 = B (2^7 - 1): B = rho_0 c_0^2 / 7.
    const double b = rho0 * c0 * c0 / 7.0;
    EXPECT_NEAR(eos.pressure(2.0 * rho0) - p0, 127.0 * b, 1e-12 * 127.0 * b);
    EXPECT_NEAR(eos.pressure(1.01 * rho0) - p0, b * (std::pow(1.01, 7) - 1), 1e-10 * b);
    // dp/drho = c^2 = c_0^2 (rho/rho_0)^(gamma - 1), at and away from rho_0.
    for (double ratio : {1.0, 0.98, 1.03}) {
      const double rho = ratio * rho0, e = 1e-4 * rho0;
      const double slope = (eos.pressure(rho + e) - eos.pressure(rho - e)) / (2 * e);
      const double c = eos.sound_speed(rho);
      EXPECT_NEAR(slope, c * c, 1e-6 * c * c) << "ratio " << ratio;
      EXPECT_NEAR(c, c0 * std::pow(ratio, 3.0), 1e-12 * c0);
    }
  }
}

TEST(SphTaitEquation, DensityInvertsPressure) {
  for (double gamma : {7.0, 1.4}) {
    const TaitEquation eos(1000.0, 50.0, gamma, 250.0);
    for (int k = -20; k <= 20; ++k) {
      const double ratio = 1.0 + 0.005 * k, rho = 1000.0 * ratio;
      EXPECT_NEAR(eos.density(eos.pressure(rho)), rho, 1e-12 * rho)
          << "gamma " << gamma << " ratio " << ratio;
    }
    EXPECT_LT(eos.pressure(990.0), eos.pressure(1000.0));  // increasing
    EXPECT_GT(eos.pressure(1010.0), eos.pressure(1000.0));
  }
  // gamma = 1.4 takes the pow path: p = B[(rho/rho_0)^1.4 - 1] + p_0, B = rho_0 c_0^2/1.4.
  const TaitEquation air(1.2, 340.0, 1.4, 0.0);
  const double b = 1.2 * 340.0 * 340.0 / 1.4;
  EXPECT_NEAR(air.pressure(1.5), b * (std::pow(1.25, 1.4) - 1), 1e-12 * b);
  // Below the tension limit p_0 - B the density is floored at 0.
  const TaitEquation water(1000.0, 20.0);
  const double bw = 1000.0 * 400.0 / 7.0;
  EXPECT_EQ(water.density(-1.5 * bw), 0.0);
  EXPECT_GT(water.density(-0.5 * bw), 0.0);
}

// ---- Fluid pair terms (section 4) ------------------------------------------------------------

TEST(SphFluidTerms, ArtificialViscosityActsOnlyOnApproachingPairs) {
  const double h = 0.013, r2 = 0.8 * h * h, eta2 = 0.01 * h * h, c = 30, rho = 1000;
  const double alpha = 0.05, beta = 0.3;
  EXPECT_EQ(artificial_viscosity(+0.2, r2, eta2, h, c, rho, alpha, beta), 0.0);  // receding
  EXPECT_EQ(artificial_viscosity(0.0, r2, eta2, h, c, rho, alpha, beta), 0.0);
  for (double v_dot_x : {-1e-6, -0.01, -0.5}) {
    const double pi = artificial_viscosity(v_dot_x, r2, eta2, h, c, rho, alpha, beta);
    const double mu = h * v_dot_x / (r2 + eta2);
    EXPECT_GT(pi, 0.0) << v_dot_x;  // dissipative: adds to the pressure term
    EXPECT_NEAR(pi, (-alpha * c * mu + beta * mu * mu) / rho, 1e-14 * std::abs(pi));
    // Each part alone is positive.
    EXPECT_GT(artificial_viscosity(v_dot_x, r2, eta2, h, c, rho, alpha, 0.0), 0.0);
    EXPECT_GT(artificial_viscosity(v_dot_x, r2, eta2, h, c, rho, 0.0, beta), 0.0);
  }
  // Stronger approach, stronger viscosity.
  EXPECT_GT(artificial_viscosity(-0.5, r2, eta2, h, c, rho, alpha, 0.0),
            artificial_viscosity(-0.1, r2, eta2, h, c, rho, alpha, 0.0));
}

// The pair passes' branch-free form from the reciprocals is the same Pi_ij, and 0 for receding
// pairs.
TEST(SphFluidTerms, ArtificialViscosityOfReciprocalsIsTheSamePi) {
  const double h = 0.013, r2 = 0.8 * h * h, eta2 = 0.01 * h * h, alpha = 0.05, beta = 0.3;
  const double c_i = 30, c_j = 31, rho_i = 1000, rho_j = 1012;
  const double inv_d2 = 1 / (r2 + eta2), inv_rho_bar = 2 / (rho_i + rho_j);
  for (double v_dot_x : {-0.5, -0.01, -1e-6, 0.0, 0.2}) {
    const double pi = artificial_viscosity(v_dot_x, r2, eta2, h, 0.5 * (c_i + c_j),
                                           0.5 * (rho_i + rho_j), alpha, beta);
    const double of_reciprocals = artificial_viscosity_of_reciprocals(v_dot_x, inv_d2, inv_rho_bar,
                                                                      h, c_i + c_j, alpha, beta);
    EXPECT_NEAR(of_reciprocals, pi, 1e-14 * std::abs(pi)) << v_dot_x;
    if (v_dot_x >= 0) {
      EXPECT_EQ(of_reciprocals, 0.0) << v_dot_x;
    }
  }
}

TEST(SphFluidTerms, SignsWithTheKernelsGradientFactor) {
  const double h = 0.01, r = 1.3 * h, r2 = r * r, eta2 = 0.01 * h * h;
  const WendlandC2 w(h);
  const double f = w.gradient_factor(r);
  ASSERT_LT(f, 0.0);
  const double volume = 1e-6;
  // Continuity: an approaching pair (v_ij . x_ij < 0) compresses i.
  EXPECT_GT(continuity_term(volume, -0.1, f), 0.0);
  EXPECT_LT(continuity_term(volume, +0.1, f), 0.0);
  EXPECT_NEAR(continuity_term(volume, -0.1, f), volume * -0.1 * f, 1e-15 * std::abs(f));
  // Density diffusion (Molteni & Colagrossi: psi = rho_j - rho_i): a denser neighbour raises
  // rho_i, a lighter one lowers it; the pair exchanges equal and opposite amounts for equal
  // volumes (mass-conserving).
  const double up = density_diffusion_term(1010.0 - 1000.0, volume, f, r2, eta2);
  const double down = density_diffusion_term(1000.0 - 1010.0, volume, f, r2, eta2);
  EXPECT_GT(up, 0.0);
  EXPECT_LT(down, 0.0);
  EXPECT_NEAR(up, -down, 1e-15 * std::abs(up));
  EXPECT_NEAR(up, 10.0 * volume * (-f * r2) / (r2 + eta2), 1e-12 * std::abs(up));
  EXPECT_EQ(density_diffusion_term(0.0, volume, f, r2, eta2), 0.0);
  // Pressure: positive pressures push i away from j (dv_i/dt = factor x_ij, factor > 0),
  // more so with an approaching pair's Pi > 0.
  const double p_rho2 = 2000.0 / (1000.0 * 1000.0);
  const double push = pressure_factor(1e-3, p_rho2, p_rho2, 0.0, f);
  EXPECT_GT(push, 0.0);
  EXPECT_NEAR(push, -1e-3 * 2 * p_rho2 * f, 1e-15 * std::abs(push));
  EXPECT_GT(pressure_factor(1e-3, p_rho2, p_rho2, 0.01, f), push);
  // Tension (negative pressures) pulls the pair together.
  EXPECT_LT(pressure_factor(1e-3, -p_rho2, -p_rho2, 0.0, f), 0.0);
  // Morris viscosity: dv_i/dt = factor v_ij with factor < 0, so it damps the relative
  // velocity; symmetric in i, j, so v_ji = -v_ij gives equal and opposite forces.
  const double fv = morris_viscosity_factor(1e-3, 2e-3, 1000.0, 1005.0, f, r2, eta2);
  EXPECT_LT(fv, 0.0);
  EXPECT_NEAR(fv, 1e-3 * 2e-3 / (1000.0 * 1005.0) * f * r2 / (r2 + eta2), 1e-15 * std::abs(fv));
  EXPECT_EQ(morris_viscosity_factor(1e-3, 2e-3, 1005.0, 1000.0, f, r2, eta2), fv);
  EXPECT_EQ(morris_viscosity_factor(1e-3, 0.0, 1005.0, 1000.0, f, r2, eta2), 0.0);
  // The pair passes' form from the reciprocals is the same factor.
  EXPECT_NEAR(
      morris_viscosity_of_reciprocals(1e-3 / (1000.0 * 1005.0), 2e-3, f, r2, 1 / (r2 + eta2)), fv,
      1e-14 * std::abs(fv));
  // The cubic spline's F has the same sign everywhere in the support.
  const CubicSpline cs(h);
  for (double q : {0.0, 0.3, 1.0, 1.7, 1.999}) EXPECT_LT(cs.gradient_factor(q * h), 0.0) << q;
}

TEST(SphFluidTerms, FourtakasCorrectionVanishesInAStillColumn) {
  // psi_ij = (rho_j - rho_i) - (rho_j^H - rho_i^H) must vanish when the densities are
  // hydrostatic; with the sign of g inverted it would double instead (section 4.1). i above j
  // by dz, gravity along -z, a column of H = 0.3 m with c_0 = 20 sqrt(g H) (section 4.2). The
  // linearised difference (rho_0/c_0^2) g dz ignores the stiffening with depth, c^2 / c_0^2 =
  // 1 + (gamma - 1) p / (gamma B) + ...: at most 1.5 % of the difference at the bottom here.
  const double g = 9.81, column = 0.3, rho0 = 1000.0, c0 = 20.0 * std::sqrt(g * column);
  const double dz = 0.013, hydrostatic = rho0 / (c0 * c0);
  const TaitEquation eos(rho0, c0);
  for (double depth_i : {0.005, 0.1, column - dz}) {
    const double rho_i = eos.density(rho0 * g * depth_i);
    const double rho_j = eos.density(rho0 * g * (depth_i + dz));
    const double difference = rho_j - rho_i;
    ASSERT_GT(difference, 0.0);         // j is below: denser
    const double g_dot_x_ij = -g * dz;  // g = (0, 0, -g), x_ij = (0, 0, +dz)
    const double expected = hydrostatic_density_difference(hydrostatic, g_dot_x_ij);
    EXPECT_NEAR(expected, rho0 * g * dz / (c0 * c0), 1e-15 * expected);  // rho_j^H > rho_i^H
    const double p_mid = rho0 * g * (depth_i + 0.5 * dz), b = rho0 * c0 * c0 / 7.0;
    const double tolerance = (6.0 / 7.0) * p_mid / b * 1.05 + 1e-4;
    EXPECT_LT(std::abs(difference - expected), tolerance * difference) << "depth " << depth_i;
    // The inverted sign would double the diffusion instead of cancelling it.
    EXPECT_GT(difference - hydrostatic_density_difference(hydrostatic, -g_dot_x_ij),
              1.9 * difference);
  }
  EXPECT_EQ(hydrostatic_density_difference(hydrostatic, 0.0), 0.0);  // horizontal pairs
}

}  // namespace
