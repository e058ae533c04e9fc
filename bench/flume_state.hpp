#pragma once
// The benchmarks' representative state: the default flume (physics/depth-integrated.md
// section 6) wet everywhere, regularised k; the caller sets the resolution.
#include <numbers>

#include "debris/shallow/config.hpp"
#include "debris/terrain/surface.hpp"

namespace debris::bench {

inline shallow::Config wet_flume() {
  constexpr double deg = std::numbers::pi / 180.0;
  shallow::Config c;
  c.surface = terrain::curved_flume(31.4 * deg, 0.40, 0.06);
  c.grid = {0, 1.08, 0, 0.18, 1, 1};
  c.internal_friction = 40 * deg;
  c.bed_friction = 29 * deg;
  c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
  c.earth_pressure.divergence_scale = 0.086;
  c.dry_depth = 4.2e-7;
  c.initial_depth = [](double x, double) { return x < 0.3 ? 0.04 : 0.01; };  // wet everywhere
  return c;
}

}  // namespace debris::bench
