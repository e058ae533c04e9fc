#include "debris/scenario/build.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "debris/core/error.hpp"
#include "debris/scenario/validate.hpp"
#include "debris/shallow/fv/solver.hpp"
#include "debris/shallow/smpm/solver.hpp"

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

// The summed depth of all initial masses at a bed point; rasters are parsed once.
std::function<double(double, double)> initial_depth(const v1::ShallowModel& model) {
  auto rasters = std::make_shared<std::vector<terrain::AsciiGrid>>(model.initial_masses_size());
  for (int m = 0; m < model.initial_masses_size(); ++m)
    if (model.initial_masses(m).has_depth_raster())
      (*rasters)[m] = parse_grid(model.initial_masses(m).depth_raster(),
                                 "shallow.initial_masses[" + std::to_string(m) + "].depth_raster");
  auto masses = std::make_shared<std::vector<v1::InitialMass>>(model.initial_masses().begin(),
                                                               model.initial_masses().end());
  return [masses, rasters](double x, double y) {
    double h = 0;
    for (size_t m = 0; m < masses->size(); ++m) h += mass_depth((*masses)[m], &(*rasters)[m], x, y);
    return h;
  };
}

// Points per direction at which the reference scales of the initial mass are sampled: the
// finite-volume cells, or the LGL node count of the subdomains.
std::pair<int, int> sampling(const v1::ShallowModel& model) {
  if (model.numerics().solver() != v1::ShallowNumerics::SMPM)
    return {model.grid().cells_x(), model.grid().cells_y()};
  const auto& n = model.numerics().smpm();
  const int order = n.has_order() ? n.order() : 8;
  return {n.subdomains_x() * order, n.subdomains_y() * order};
}

shallow::SmpmConfig smpm_config(const v1::SmpmNumerics& n) {
  shallow::SmpmConfig c;
  c.order = n.has_order() ? n.order() : 8;
  c.subdomains_x = n.subdomains_x();
  c.subdomains_y = n.subdomains_y();
  c.filter_order = n.has_filter_order() ? n.filter_order() : 12;
  c.filter_strength = n.has_filter_strength() ? n.filter_strength() : 36.84;
  c.interfacial_averaging = n.interfacial_averaging();
  c.integrator = n.time_integrator() == v1::SmpmNumerics::SSP_RK3
                     ? shallow::TimeIntegrator::ssp_rk3
                     : shallow::TimeIntegrator::ssp_rk43;
  return c;
}

bool is_smpm(const v1::ShallowModel& model) {
  return model.numerics().solver() == v1::ShallowNumerics::SMPM;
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
  c.limiter =
      n.limiter() == v1::ShallowNumerics::MC ? shallow::Limiter::mc : shallow::Limiter::minmod;
  c.curvature = n.has_curvature() ? n.curvature() : true;
  c.initial_depth = initial_depth(model);
  c.smpm = smpm_config(n.smpm());
  const bool rk3 = c.smpm.integrator == shallow::TimeIntegrator::ssp_rk3;
  c.cfl = n.has_cfl() ? n.cfl() : !is_smpm(model) ? 0.45 : rk3 ? 0.25 : 0.5;  // sections 4.3, 5

  // Reference scales of the initial mass (physics/depth-integrated.md section 2).
  const auto [sx, sy] = sampling(model);
  const double dx = (c.grid.x_max - c.grid.x_min) / sx, dy = (c.grid.y_max - c.grid.y_min) / sy;
  double h_max = 0, x_lo = c.grid.x_max, x_hi = c.grid.x_min, x_at_max = c.grid.x_min;
  for (int j = 0; j < sy; ++j)
    for (int i = 0; i < sx; ++i) {
      const double x = c.grid.x_min + (i + 0.5) * dx;
      const double h = c.initial_depth(x, c.grid.y_min + (j + 0.5) * dy);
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
    const auto config = shallow_config(scenario.shallow());
    if (is_smpm(scenario.shallow())) return std::make_unique<shallow::smpm::SpectralSolver>(config);
    return std::make_unique<shallow::fv::FiniteVolumeSolver>(config);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError("shallow", e.what());
  }
}

std::string describe_scenario(const v1::Scenario& scenario) {
  const auto& m = scenario.shallow();
  const std::string to = ", to t = " + std::to_string(scenario.end_time()) + " s";
  if (is_smpm(m)) {
    const auto c = smpm_config(m.numerics().smpm());
    return "shallow/smpm N = " + std::to_string(c.order) + ", " + std::to_string(c.subdomains_x) +
           " x " + std::to_string(c.subdomains_y) + " subdomains" + to;
  }
  return "shallow/finite_volume " + std::to_string(m.grid().cells_x()) + " x " +
         std::to_string(m.grid().cells_y()) + " cells" + to;
}

}  // namespace debris::scenario
