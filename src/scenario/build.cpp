#include "debris/scenario/build.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "debris/core/error.hpp"
#include "debris/scenario/validate.hpp"
#include "debris/shallow/fv/solver.hpp"

namespace debris::scenario {

namespace {

constexpr double degree = std::numbers::pi / 180.0;

terrain::AsciiGrid parse_grid(const v1::AsciiGrid& grid, const std::string& field) {
  try {
    return terrain::parse_ascii_grid(grid.content());
  } catch (const std::exception& e) {
    throw ScenarioError(field + ".content", e.what());
  }
}

shallow::BoundaryType boundary(v1::Boundaries::Type type) {
  switch (type) {
    case v1::Boundaries::NO_SLIP_WALL:
      return shallow::BoundaryType::no_slip_wall;
    case v1::Boundaries::OUTFLOW:
      return shallow::BoundaryType::outflow;
    default:
      return shallow::BoundaryType::slip_wall;
  }
}

// Depth of one initial mass at the bed point (x, y).
double mass_depth(const v1::InitialMass& mass, const terrain::AsciiGrid* raster, double x,
                  double y) {
  switch (mass.shape_case()) {
    case v1::InitialMass::kBox: {
      const auto& b = mass.box();
      return x >= b.x_min() && x <= b.x_max() && y >= b.y_min() && y <= b.y_max() ? b.depth() : 0;
    }
    case v1::InitialMass::kWedge: {
      const auto& w = mass.wedge();
      if (x < w.x_min() || x > w.x_max() || y < w.y_min() || y > w.y_max()) return 0;
      const double s = (x - w.x_min()) / (w.x_max() - w.x_min());
      return w.depth_at_x_min() + s * (w.depth_at_x_max() - w.depth_at_x_min());
    }
    case v1::InitialMass::kCylinder: {
      const auto& c = mass.cylinder();
      return std::hypot(x - c.center_x(), y - c.center_y()) <= c.radius() ? c.depth() : 0;
    }
    case v1::InitialMass::kGaussian: {
      const auto& g = mass.gaussian();
      const double r2 = std::pow(x - g.center_x(), 2) + std::pow(y - g.center_y(), 2);
      return g.depth() * std::exp(-r2 / (2 * g.sigma() * g.sigma()));
    }
    case v1::InitialMass::kDepthRaster: {
      if (x < raster->xllcorner || x > raster->x_max() || y < raster->yllcorner ||
          y > raster->y_max())
        return 0;
      return std::max(0.0, raster->sample(x, y));
    }
    case v1::InitialMass::SHAPE_NOT_SET:
      break;
  }
  return 0;
}

std::vector<double> initial_depth(const v1::ShallowModel& model, const shallow::GridConfig& g) {
  std::vector<terrain::AsciiGrid> rasters(model.initial_masses_size());
  for (int m = 0; m < model.initial_masses_size(); ++m)
    if (model.initial_masses(m).has_depth_raster())
      rasters[m] = parse_grid(model.initial_masses(m).depth_raster(),
                              "shallow.initial_masses[" + std::to_string(m) + "].depth_raster");
  const double dx = (g.x_max - g.x_min) / g.cells_x, dy = (g.y_max - g.y_min) / g.cells_y;
  std::vector<double> depth(static_cast<size_t>(g.cells_x) * g.cells_y, 0.0);
  for (int j = 0; j < g.cells_y; ++j)
    for (int i = 0; i < g.cells_x; ++i) {
      const double x = g.x_min + (i + 0.5) * dx, y = g.y_min + (j + 0.5) * dy;
      double h = 0;
      for (int m = 0; m < model.initial_masses_size(); ++m)
        h += mass_depth(model.initial_masses(m), &rasters[m], x, y);
      depth[static_cast<size_t>(j) * g.cells_x + i] = h;
    }
  return depth;
}

}  // namespace

std::shared_ptr<const terrain::Surface> build_surface(const v1::Terrain& terrain) {
  switch (terrain.surface_case()) {
    case v1::Terrain::kPlane:
      return terrain::inclined_plane(terrain.plane().slope_deg() * degree);
    case v1::Terrain::kFlume:
      return terrain::curved_flume(terrain.flume().chute_slope_deg() * degree,
                                   terrain.flume().chute_length(),
                                   terrain.flume().transition_length());
    case v1::Terrain::kRaster:
      return terrain::raster_surface(parse_grid(terrain.raster(), "shallow.terrain.raster"));
    case v1::Terrain::SURFACE_NOT_SET:
      break;
  }
  throw ScenarioError("shallow.terrain", "one of plane, flume or raster is required");
}

shallow::Config shallow_config(const v1::ShallowModel& model) {
  shallow::Config c;
  c.surface = build_surface(model.terrain());
  const auto& g = model.grid();
  c.grid = {g.x_min(), g.x_max(), g.y_min(), g.y_max(), g.cells_x(), g.cells_y()};
  c.internal_friction = model.material().internal_friction_deg() * degree;
  c.bed_friction = model.material().bed_friction_deg() * degree;
  c.density = model.material().has_density() ? model.material().density() : 1550.0;
  c.beta = model.has_beta() ? model.beta() : 1.0;
  const auto& b = model.boundaries();
  c.boundaries = {boundary(b.x_min()), boundary(b.x_max()), boundary(b.y_min()),
                  boundary(b.y_max())};
  const auto& n = model.numerics();
  c.cfl = n.has_cfl() ? n.cfl() : 0.45;
  c.limiter =
      n.limiter() == v1::ShallowNumerics::MC ? shallow::Limiter::mc : shallow::Limiter::minmod;
  c.curvature = n.has_curvature() ? n.curvature() : true;
  c.initial_depth = initial_depth(model, c.grid);

  // Reference scales of the initial mass (physics/depth-integrated.md section 2).
  const double dx = (c.grid.x_max - c.grid.x_min) / c.grid.cells_x;
  double h_max = 0, x_lo = c.grid.x_max, x_hi = c.grid.x_min, x_at_max = c.grid.x_min;
  for (size_t k = 0; k < c.initial_depth.size(); ++k) {
    const double h = c.initial_depth[k];
    const double x = c.grid.x_min + (static_cast<double>(k % c.grid.cells_x) + 0.5) * dx;
    if (h > 0) x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
    if (h > h_max) h_max = h, x_at_max = x;
  }
  if (!(h_max > 0))
    throw ScenarioError("shallow.initial_masses", "put no material inside the grid");
  c.dry_depth = n.has_dry_depth() ? n.dry_depth() : 1e-5 * h_max;  // section 4.4 default
  const double g_z =
      c.gravity * std::cos(c.surface->inclination(x_at_max, 0.5 * (g.y_min() + g.y_max())));
  const double u_ref = std::sqrt(g_z * h_max);
  const double l_ref = x_hi - x_lo + dx;

  const auto& k = model.earth_pressure();
  switch (k.mode()) {
    case v1::EarthPressure::ACTIVE_PASSIVE:
      c.earth_pressure.mode = shallow::EarthPressureMode::active_passive;
      break;
    case v1::EarthPressure::REGULARISED:
      c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
      break;
    default:
      c.earth_pressure.mode = shallow::EarthPressureMode::constant;
  }
  c.earth_pressure.constant_value = k.has_value() ? k.value() : 1.0;
  // eps_div = 0.01 U_ref / L_ref (section 2, assumed default).
  c.earth_pressure.divergence_scale =
      k.has_divergence_scale() ? k.divergence_scale() : 0.01 * u_ref / l_ref;
  c.earth_pressure.hydrostatic_at_rest = k.hydrostatic_at_rest();
  c.earth_pressure.speed_at_rest = 1e-3 * u_ref;
  return c;
}

std::unique_ptr<runtime::Simulation> build_simulation(const v1::Scenario& scenario) {
  require_valid(scenario);
  try {
    return std::make_unique<shallow::fv::FiniteVolumeSolver>(shallow_config(scenario.shallow()));
  } catch (const std::invalid_argument& e) {
    throw ScenarioError("shallow", e.what());
  }
}

std::string describe_scenario(const v1::Scenario& scenario) {
  const auto& g = scenario.shallow().grid();
  return "shallow/finite_volume " + std::to_string(g.cells_x()) + " x " +
         std::to_string(g.cells_y()) + " cells, to t = " + std::to_string(scenario.end_time()) +
         " s";
}

}  // namespace debris::scenario
