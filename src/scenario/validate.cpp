#include "debris/scenario/validate.hpp"

#include <cmath>
#include <sstream>

#include "debris/terrain/surface.hpp"

namespace debris::scenario {

namespace {

// Limits that keep a scenario within what one machine can run.
constexpr double max_cells = 5.0e7;
constexpr double max_snapshots = 1.0e5;

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

class Checker {
 public:
  void fail(const std::string& field, const std::string& reason) {
    errors.push_back({field, reason});
  }
  // lo < v < hi (open) or lo <= v (closed_lo) ...; NaN and infinity always fail.
  void range(const std::string& field, double v, double lo, double hi, bool lo_open, bool hi_open) {
    const bool ok =
        std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    if (!ok)
      fail(field, std::string("must be in ") + (lo_open ? "(" : "[") + number(lo) + ", " +
                      number(hi) + (hi_open ? ")" : "]") + ", got " + number(v));
  }
  void positive(const std::string& field, double v) {
    if (!(std::isfinite(v) && v > 0)) fail(field, "must be a positive number, got " + number(v));
  }
  void ordered(const std::string& lo_field, double lo, const std::string& hi_field, double hi) {
    if (!(std::isfinite(lo) && std::isfinite(hi) && hi > lo))
      fail(hi_field,
           "must be greater than " + lo_field + " (" + number(lo) + "), got " + number(hi));
  }
  std::vector<FieldError> errors;
};

void check_raster(Checker& c, const v1::AsciiGrid& grid, const std::string& field,
                  terrain::AsciiGrid* parsed) {
  if (grid.content().empty()) {
    c.fail(field + (grid.path().empty() ? ".content" : ".path"),
           grid.path().empty() ? "is required (the text of an ESRI ASCII grid)"
                               : "files are not read by the server: submit with the debris "
                                 "CLI, which inlines them");
    return;
  }
  try {
    *parsed = terrain::parse_ascii_grid(grid.content());
  } catch (const std::exception& e) {
    c.fail(field + ".content", e.what());
  }
}

void check_terrain(Checker& c, const v1::ShallowModel& m, terrain::AsciiGrid* raster) {
  const auto& t = m.terrain();
  const std::string f = "shallow.terrain";
  switch (t.surface_case()) {
    case v1::Terrain::kPlane:
      c.range(f + ".plane.slope_deg", t.plane().slope_deg(), 0, 90, false, true);
      break;
    case v1::Terrain::kFlume:
      c.range(f + ".flume.chute_slope_deg", t.flume().chute_slope_deg(), 0, 90, true, true);
      c.positive(f + ".flume.chute_length", t.flume().chute_length());
      c.positive(f + ".flume.transition_length", t.flume().transition_length());
      break;
    case v1::Terrain::kRaster:
      check_raster(c, t.raster(), f + ".raster", raster);
      break;
    case v1::Terrain::SURFACE_NOT_SET:
      c.fail(f, "one of plane, flume or raster is required");
      break;
  }
}

void check_grid(Checker& c, const v1::ShallowModel& m, const terrain::AsciiGrid& raster) {
  const auto& g = m.grid();
  const std::string f = "shallow.grid";
  if (!m.has_grid()) {
    c.fail(f, "is required (x_min, x_max, y_min, y_max, and cells_x, cells_y for FINITE_VOLUME)");
    return;
  }
  c.ordered(f + ".x_min", g.x_min(), f + ".x_max", g.x_max());
  c.ordered(f + ".y_min", g.y_min(), f + ".y_max", g.y_max());
  if (m.numerics().solver() == v1::ShallowNumerics::SMPM) {
    const auto& n = m.numerics().smpm();
    const std::string sf = "shallow.numerics.smpm";
    const int order = n.has_order() ? n.order() : 8;
    if (order < 2 || order > 16) c.fail(sf + ".order", "must be in [2, 16], got " + number(order));
    if (n.subdomains_x() < 1)
      c.fail(sf + ".subdomains_x", "must be at least 1, got " + number(n.subdomains_x()));
    if (n.subdomains_y() < 1)
      c.fail(sf + ".subdomains_y", "must be at least 1, got " + number(n.subdomains_y()));
    if (static_cast<double>(n.subdomains_x()) * n.subdomains_y() * (order + 1) * (order + 1) >
        max_cells)
      c.fail(sf + ".subdomains_x", "the number of nodes must not exceed " + number(max_cells));
    if (n.has_filter_order() && (n.filter_order() < 1 || n.filter_order() > 100))
      c.fail(sf + ".filter_order", "must be in [1, 100], got " + number(n.filter_order()));
    if (n.has_filter_strength())
      c.range(sf + ".filter_strength", n.filter_strength(), 0, 100, true, false);
    if (m.terrain().has_raster())
      c.fail("shallow.numerics.solver",
             "SMPM runs on the plane and the flume; use FINITE_VOLUME "
             "for a terrain raster");
    return;
  }
  if (g.cells_x() < 1) c.fail(f + ".cells_x", "must be at least 1, got " + number(g.cells_x()));
  if (g.cells_y() < 1) c.fail(f + ".cells_y", "must be at least 1, got " + number(g.cells_y()));
  if (static_cast<double>(g.cells_x()) * g.cells_y() > max_cells)
    c.fail(f + ".cells_x", "cells_x * cells_y must not exceed " + number(max_cells));
  if (raster.ncols > 0 && (g.x_min() < raster.xllcorner || g.x_max() > raster.x_max() ||
                           g.y_min() < raster.yllcorner || g.y_max() > raster.y_max()))
    c.fail(f, "must lie inside the terrain raster [" + number(raster.xllcorner) + ", " +
                  number(raster.x_max()) + "] x [" + number(raster.yllcorner) + ", " +
                  number(raster.y_max()) + "]");
}

void check_material(Checker& c, const v1::Material& m) {
  const std::string f = "shallow.material";
  c.range(f + ".internal_friction_deg", m.internal_friction_deg(), 0, 90, true, true);
  c.range(f + ".bed_friction_deg", m.bed_friction_deg(), 0, 90, false, true);
  if (m.bed_friction_deg() > m.internal_friction_deg())
    c.fail(f + ".bed_friction_deg", "must not exceed " + f + ".internal_friction_deg (" +
                                        number(m.internal_friction_deg()) + "), got " +
                                        number(m.bed_friction_deg()));
  if (m.has_density()) c.positive(f + ".density", m.density());
}

void check_masses(Checker& c, const v1::ShallowModel& m) {
  if (m.initial_masses_size() == 0) c.fail("shallow.initial_masses", "at least one is required");
  for (int i = 0; i < m.initial_masses_size(); ++i) {
    const auto& mass = m.initial_masses(i);
    const std::string f = "shallow.initial_masses[" + std::to_string(i) + "]";
    switch (mass.shape_case()) {
      case v1::InitialMass::kBox:
        c.ordered(f + ".box.x_min", mass.box().x_min(), f + ".box.x_max", mass.box().x_max());
        c.ordered(f + ".box.y_min", mass.box().y_min(), f + ".box.y_max", mass.box().y_max());
        c.positive(f + ".box.depth", mass.box().depth());
        break;
      case v1::InitialMass::kWedge: {
        const auto& w = mass.wedge();
        c.ordered(f + ".wedge.x_min", w.x_min(), f + ".wedge.x_max", w.x_max());
        c.ordered(f + ".wedge.y_min", w.y_min(), f + ".wedge.y_max", w.y_max());
        c.range(f + ".wedge.depth_at_x_min", w.depth_at_x_min(), 0, 1e4, false, false);
        c.range(f + ".wedge.depth_at_x_max", w.depth_at_x_max(), 0, 1e4, false, false);
        if (!(w.depth_at_x_min() + w.depth_at_x_max() > 0))
          c.fail(f + ".wedge", "depth_at_x_min or depth_at_x_max must be positive");
        break;
      }
      case v1::InitialMass::kCylinder:
        c.positive(f + ".cylinder.radius", mass.cylinder().radius());
        c.positive(f + ".cylinder.depth", mass.cylinder().depth());
        break;
      case v1::InitialMass::kGaussian:
        c.positive(f + ".gaussian.sigma", mass.gaussian().sigma());
        c.positive(f + ".gaussian.depth", mass.gaussian().depth());
        break;
      case v1::InitialMass::kDepthRaster: {
        terrain::AsciiGrid parsed;
        check_raster(c, mass.depth_raster(), f + ".depth_raster", &parsed);
        break;
      }
      case v1::InitialMass::SHAPE_NOT_SET:
        c.fail(f, "one of box, wedge, cylinder, gaussian or depth_raster is required");
        break;
    }
  }
}

void check_numerics(Checker& c, const v1::ShallowModel& m) {
  const auto& n = m.numerics();
  const std::string f = "shallow.numerics";
  if (n.has_cfl()) c.range(f + ".cfl", n.cfl(), 0, 1, true, false);
  if (n.has_dry_depth()) c.positive(f + ".dry_depth", n.dry_depth());
  if (m.has_beta()) c.range("shallow.beta", m.beta(), 1, 2, false, false);
  const auto& k = m.earth_pressure();
  if (k.has_value()) c.range("shallow.earth_pressure.value", k.value(), 0, 100, true, false);
  if (k.has_divergence_scale())
    c.positive("shallow.earth_pressure.divergence_scale", k.divergence_scale());
}

}  // namespace

std::vector<FieldError> validate_scenario(const v1::Scenario& s) {
  Checker c;
  c.positive("end_time", s.end_time());
  c.positive("output_interval", s.output_interval());
  if (std::isfinite(s.end_time()) && s.output_interval() > 0 &&
      s.end_time() / s.output_interval() > max_snapshots)
    c.fail("output_interval", "gives more than " + number(max_snapshots) +
                                  " snapshots for end_time " + number(s.end_time()));
  if (s.output_times_size() > max_snapshots)
    c.fail("output_times", "more than " + number(max_snapshots) + " times");
  for (int i = 0; i < s.output_times_size(); ++i)
    c.range("output_times[" + std::to_string(i) + "]", s.output_times(i), 0, s.end_time(), true,
            false);
  if (!s.has_shallow()) {
    c.fail("model", "a model is required: shallow (depth-integrated)");
    return c.errors;
  }
  const auto& m = s.shallow();
  terrain::AsciiGrid raster;
  check_terrain(c, m, &raster);
  check_grid(c, m, raster);
  check_material(c, m.material());
  check_masses(c, m);
  check_numerics(c, m);
  return c.errors;
}

void require_valid(const v1::Scenario& scenario) {
  auto errors = validate_scenario(scenario);
  if (!errors.empty()) throw ScenarioError(std::move(errors));
}

}  // namespace debris::scenario
