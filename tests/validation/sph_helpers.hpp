#pragma once
// Shared set-up of the SPH validation cases (physics/sph-dem.md section 12).
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "debris/sph/geometry.hpp"
#include "debris/sph/solver.hpp"

namespace debris::test {

// Steps to t_end with the solver's own time step; `after_step` runs after every step.
inline void run_sph_to(sph::ParticleSolver& s, double t_end,
                       const std::function<void()>& after_step = {}) {
  while (s.time() < t_end * (1 - 1e-12)) {
    s.advance(std::min(s.stable_time_step(), t_end - s.time()));
    if (after_step) after_step();
  }
}

inline double sph_diagnostic(const sph::ParticleSolver& s, const std::string& name) {
  for (const auto& [n, v] : s.diagnostics()) {
    if (n == name) return v;
  }
  return std::nan("");
}

// Total mass summed in particle-id order, so that sorting does not change its last bits.
inline double total_mass(const sph::ParticleSet& f) {
  std::vector<std::pair<std::uint32_t, double>> by_id(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) by_id[i] = {f.id[i], f.mass[i]};
  std::sort(by_id.begin(), by_id.end());
  double m = 0;
  for (const auto& [id, mass] : by_id) m += mass;
  return m;
}

// Mean of `value(i)` over the particles in each horizontal layer k (|z - (k + 1/2) dx| < dx/2),
// for layers k = 0 .. layers - 1; NaN where a layer is empty.
inline std::vector<double> layer_means(const sph::ParticleSet& f, double dx, int layers,
                                       const std::function<double(std::size_t)>& value,
                                       const std::function<bool(std::size_t)>& keep = {}) {
  std::vector<double> sum(layers, 0.0), count(layers, 0.0);
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (keep && !keep(i)) continue;
    const int k = static_cast<int>(std::floor(f.z[i] / dx));
    if (k < 0 || k >= layers) continue;
    sum[k] += value(i);
    count[k] += 1;
  }
  for (int k = 0; k < layers; ++k) sum[k] = count[k] > 0 ? sum[k] / count[k] : std::nan("");
  return sum;
}

}  // namespace debris::test
