#pragma once
// Shared set-up for the SMPM validation tests (the finite-volume helpers plus SMPM specifics).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <vector>

#include "debris/shallow/earth_pressure.hpp"
#include "debris/shallow/fv/solver.hpp"
#include "debris/shallow/smpm/lgl.hpp"
#include "debris/shallow/smpm/solver.hpp"
#include "fv_helpers.hpp"

namespace debris::test {

// An SMPM config over [x0, x1] x [y0, y1]: N, Sub_x x Sub_y, walls, constant k = 1, delta = 0,
// SSP-RK(4,3) with C = 0.5 (section 4.3).
inline shallow::Config smpm_config(std::shared_ptr<const terrain::Surface> surface, double x0,
                                   double x1, double y0, double y1, int order, int sub_x,
                                   int sub_y) {
  shallow::Config c = base_config(std::move(surface), x0, x1, y0, y1, 1, 1);
  c.smpm.order = order;
  c.smpm.subdomains_x = sub_x;
  c.smpm.subdomains_y = sub_y;
  c.cfl = 0.5;
  return c;
}

// ID2 wedge behind the gate at x_g = 0.10 m (section 6).
inline double flume_id2_depth(double x) {
  const double d = 0.10 - x;
  return (d >= 0 && d <= 0.06895) ? 0.04207255 * (1.0 - d / 0.06895) : 0.0;
}

// The Denlinger & Iverson flume with the ID2 wedge (section 6) at N = 8 on sub_x x sub_y
// subdomains: phi_int 40, delta 29 degrees, h_dry 4.2e-7 m, constant k = 1, end walls slip.
inline shallow::Config flume_id2_config(int sub_x, int sub_y, shallow::BoundaryType side_walls) {
  shallow::Config c =
      smpm_config(terrain::curved_flume(rad(31.4), 0.40, 0.06), 0, 1.08, 0, 0.18, 8, sub_x, sub_y);
  c.internal_friction = rad(40);
  c.bed_friction = rad(29);
  c.dry_depth = 4.2e-7;  // section 6: 1e-5 h_max(0)
  c.boundaries.y_min = c.boundaries.y_max = side_walls;
  set_depth(c, [](double x, double) { return flume_id2_depth(x); });
  return c;
}

// The Savage-Hutter parabolic cap of section 7.2 on a 35 degree incline over [-1.2, 4.6] x
// [0, 0.1] (1D: Sub_y = 1 or one cell across, slip side walls): phi_int 40, phi_bed 30 degrees,
// k = k_act (the cap only extends), h = h0 (1 - x^2/L0^2)_+ about x_c0 = 0. Its edges x = +-1
// lie on interfaces for 29, 58 or 116 subdomains.
constexpr double kCapH0 = 0.05, kCapL0 = 1.0, kCapX0 = -1.2, kCapX1 = 4.6, kCapWidth = 0.1;
// The closed form at s = L/L0 = 2 (section 7.2 table): t, x_c - x_c0 and h_max = h0 / s.
constexpr double kCapTime2 = 2.001535, kCapCentre2 = 1.977564, kCapDepth2 = 0.025;

inline shallow::Config parabolic_cap(shallow::Config c) {
  c.internal_friction = rad(40);
  c.bed_friction = rad(30);
  c.earth_pressure.mode = shallow::EarthPressureMode::constant;
  c.earth_pressure.constant_value = shallow::k_active(rad(40), rad(30));
  c.dry_depth = 1e-5 * kCapH0;
  set_depth(c, [](double x, double) {
    return std::max(0.0, kCapH0 * (1.0 - x * x / (kCapL0 * kCapL0)));
  });
  return c;
}

inline shallow::Config smpm_parabolic_cap(int sub_x) {
  return parabolic_cap(
      smpm_config(terrain::inclined_plane(rad(35)), kCapX0, kCapX1, 0, kCapWidth, 8, sub_x, 1));
}

inline shallow::Config fv_parabolic_cap(int cells) {
  return parabolic_cap(
      base_config(terrain::inclined_plane(rad(35)), kCapX0, kCapX1, 0, kCapWidth, cells, 1));
}

// Step any Simulation to exactly t_end (last step shortened); `after_step` runs after each.
inline void run_sim_to(runtime::Simulation& s, double t_end,
                       const std::function<void()>& after_step = {}) {
  while (s.time() < t_end * (1 - 1e-14)) {
    const double dt = std::min(s.stable_time_step(), t_end - s.time());
    s.advance(dt);
    if (after_step) after_step();
  }
}

// Fixed steps of dt up to t_end (the last one shortened).
inline void run_fixed_dt(runtime::Simulation& s, double t_end, double dt) {
  while (s.time() < t_end * (1 - 1e-14)) s.advance(std::min(dt, t_end - s.time()));
}

// Evaluates the SMPM polynomial of `values` at bed point (x, y): the subdomain holding the
// point, Lagrange interpolation on its LGL nodes in x and y.
class SmpmSampler {
 public:
  explicit SmpmSampler(const shallow::smpm::SpectralSolver& s) : s_(s) {}
  double operator()(const std::vector<double>& values, double x, double y) const {
    const int ex = locate(s_.faces_x(), x), ey = locate(s_.faces_y(), y);
    const double xi = reference(s_.faces_x(), ex, x), eta = reference(s_.faces_y(), ey, y);
    const auto& nodes = s_.basis().nodes;
    const Eigen::MatrixXd lx = shallow::smpm::interpolation_matrix(nodes, {xi});
    const Eigen::MatrixXd ly = shallow::smpm::interpolation_matrix(nodes, {eta});
    const int e = ey * s_.subdomains_x() + ex, n1 = s_.order() + 1;
    double v = 0;
    for (int j = 0; j < n1; ++j) {
      for (int i = 0; i < n1; ++i) v += lx(0, i) * ly(0, j) * values[s_.index(e, i, j)];
    }
    return v;
  }

 private:
  static int locate(const std::vector<double>& faces, double x) {
    const int n = static_cast<int>(faces.size()) - 1;
    const auto it = std::upper_bound(faces.begin(), faces.end(), x);
    return std::clamp(static_cast<int>(it - faces.begin()) - 1, 0, n - 1);
  }
  static double reference(const std::vector<double>& faces, int e, double x) {
    return std::clamp(2.0 * (x - faces[e]) / (faces[e + 1] - faces[e]) - 1.0, -1.0, 1.0);
  }
  const shallow::smpm::SpectralSolver& s_;
};

// A bound on any speed of a mass released at rest, from the initial state: the free fall
// sqrt(2 g (z_top - z_low)) from the highest material point (bed + h cos zeta) to the lowest
// bed point, plus the dam-break front speed 2 sqrt(k g h_max) that the earth pressure can add
// (Ritter 1892). Friction only lowers it. Sampled at the points (x[c], y[c]) of depth h[c].
inline double release_speed_bound(const shallow::Config& config, double k_max,
                                  const std::vector<double>& x, const std::vector<double>& y,
                                  const std::vector<double>& h) {
  const terrain::Surface& surface = *config.surface;
  double z_top = -std::numeric_limits<double>::infinity();
  double z_low = std::numeric_limits<double>::infinity();
  double h_max = 0;
  for (std::size_t c = 0; c < h.size(); ++c) {
    const double z = surface.position(x[c], y[c])[2];
    if (h[c] > 0) z_top = std::max(z_top, z + h[c] * std::cos(surface.inclination(x[c], y[c])));
    z_low = std::min(z_low, z);
    h_max = std::max(h_max, h[c]);
  }
  const double g = config.gravity;
  return std::sqrt(2 * g * (z_top - z_low)) + 2 * std::sqrt(k_max * g * h_max);
}
// On the SMPM nodes.
inline double release_speed_bound(const shallow::smpm::SpectralSolver& s, double k_max) {
  return release_speed_bound(s.config(), k_max, s.node_x(), s.node_y(), s.depth());
}
// On the finite-volume cell centres.
inline double release_speed_bound(const shallow::fv::FiniteVolumeSolver& s, double k_max) {
  std::vector<double> x(s.depth().size()), y(s.depth().size());
  for (int j = 0; j < s.cells_y(); ++j) {
    for (int i = 0; i < s.cells_x(); ++i) {
      x[j * s.cells_x() + i] = s.cell_x(i);
      y[j * s.cells_x() + i] = s.cell_y(j);
    }
  }
  return release_speed_bound(s.config(), k_max, x, y, s.depth());
}

// The large-mode check of the implicit k(div) tests: runs s (its mode already set) to t_end, by
// its own step when explicit (the reference, whose h u is stored in `reference`) or at the fixed
// dt when implicit, and returns max |h u - h u_reference| / (h0 u0) at the end.
template <class Solver>
double large_mode_gap(Solver& s, bool implicit, double dt, double t_end, double h0, double u0,
                      std::vector<double>& reference, const char* label) {
  if (implicit) {
    run_fixed_dt(s, t_end, dt);
  } else {
    run_sim_to(s, t_end);
    reference = s.momentum_x();
  }
  double worst = 0;
  for (std::size_t n = 0; n < reference.size(); ++n) {
    worst = std::max(worst, std::abs(s.momentum_x()[n] - reference[n]) / (h0 * u0));
  }
  std::printf(
      "%s large mode, %s k(div): %ld steps to %.2f s, max |hu - hu_explicit| / (h0 u0) = "
      "%.3e\n",
      label, implicit ? "implicit" : "explicit", s.step_count(), s.time(), worst);
  return worst;
}

inline double min_of(const std::vector<double>& a) {
  return a.empty() ? 0.0 : *std::min_element(a.begin(), a.end());
}

}  // namespace debris::test
