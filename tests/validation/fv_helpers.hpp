#pragma once
// Shared set-up for the finite-volume validation tests.
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "debris/shallow/config.hpp"
#include "debris/shallow/fv/solver.hpp"

namespace debris::test {

inline double rad(double deg) { return deg * M_PI / 180.0; }

// A config over [x0, x1] x [y0, y1] with nx x ny cells, walls, constant k = 1, delta = 0.
inline shallow::Config base_config(std::shared_ptr<const terrain::Surface> surface, double x0,
                                   double x1, double y0, double y1, int nx, int ny) {
  shallow::Config c;
  c.surface = std::move(surface);
  c.grid = {x0, x1, y0, y1, nx, ny};
  c.dry_depth = 1e-6;
  c.initial_depth = [](double, double) { return 0.0; };
  return c;
}

// The initial depth h(x, y), sampled by the solver at its cell centres.
inline void set_depth(shallow::Config& c, const std::function<double(double, double)>& h) {
  c.initial_depth = h;
}

inline double diagnostic(const runtime::Simulation& s, const std::string& name) {
  for (const auto& [n, v] : s.diagnostics()) {
    if (n == name) return v;
  }
  return std::nan("");
}

// Step to exactly t_end (the last step is shortened); `after_step` runs after every step.
inline void run_to(shallow::fv::FiniteVolumeSolver& s, double t_end,
                   const std::function<void()>& after_step = {}) {
  while (s.time() < t_end * (1 - 1e-14)) {
    const double dt = std::min(s.stable_time_step(), t_end - s.time());
    s.advance(dt);
    if (after_step) after_step();
  }
}

inline double max_abs(const std::vector<double>& a) {
  double m = 0;
  for (double x : a) m = std::max(m, std::abs(x));
  return m;
}

}  // namespace debris::test
