#pragma once
// Shared set-up for the SMPM validation tests (the finite-volume helpers plus SMPM specifics).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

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

inline double min_of(const std::vector<double>& a) {
  return a.empty() ? 0.0 : *std::min_element(a.begin(), a.end());
}

}  // namespace debris::test
