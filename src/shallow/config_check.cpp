#include "debris/shallow/config_check.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace debris::shallow {

void check_common(const Config& c, const std::string& solver) {
  const auto invalid = [&](const std::string& what) {
    throw std::invalid_argument(solver + ": " + what);
  };
  const GridConfig& g = c.grid;
  constexpr double right_angle = std::numbers::pi / 2;
  if (!c.surface) invalid("no surface");
  if (!(g.x_max > g.x_min) || !(g.y_max > g.y_min)) invalid("empty grid rectangle");
  if (!c.initial_depth) invalid("no initial depth");
  if (!(c.dry_depth > 0) || !std::isfinite(c.dry_depth)) invalid("dry_depth must be > 0");
  if (!(c.cfl > 0 && c.cfl <= 1)) invalid("cfl must lie in (0, 1]");
  if (!(c.beta >= 1) || !std::isfinite(c.beta)) invalid("beta must be >= 1");
  if (!(c.gravity > 0) || !std::isfinite(c.gravity)) invalid("gravity must be > 0");
  if (!(c.bed_friction >= 0 && c.bed_friction < right_angle))
    invalid("bed_friction must lie in [0, 90) degrees");
  if (!(c.internal_friction >= 0 && c.internal_friction < right_angle))
    invalid("internal_friction must lie in [0, 90) degrees");
  const double tolerance = c.earth_pressure.implicit_tolerance;
  if (!(tolerance > 0 && tolerance <= 0.1))
    invalid("earth_pressure.implicit_tolerance must lie in (0, 0.1]");
}

}  // namespace debris::shallow
