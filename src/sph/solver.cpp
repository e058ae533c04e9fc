// Weakly compressible SPH solver (physics/sph-dem.md sections 3-5, 8, 11).
#include "debris/sph/solver.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "debris/sph/pair_buffer.hpp"
#include "debris/sph/walls.hpp"

namespace debris::sph {

// Vec3 arithmetic for the boulders (std::array: no argument-dependent lookup).
using dem::operator+;
using dem::operator-;
using dem::operator*;
using dem::operator+=;
using dem::operator-=;
namespace {

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("SPH: " + what); }

// The sum of per-boulder vectors (forces), in boulder order.
dem::Vec3 total(const std::vector<dem::Vec3>& per_boulder) {
  dem::Vec3 sum{};
  for (const dem::Vec3& v : per_boulder) sum += v;
  return sum;
}

const Config& validated(const Config& c) {
  if (!(c.spacing > 0) || !std::isfinite(c.spacing)) invalid("spacing must be > 0");
  const Numerics& n = c.numerics;
  if (!(n.h_over_dx >= 1.0 && n.h_over_dx <= 2.0)) invalid("h_over_dx must lie in [1, 2]");
  if (!(c.fluid.reference_density > 0)) invalid("reference density must be > 0");
  if (!(c.fluid.sound_speed > 0) || !std::isfinite(c.fluid.sound_speed)) {
    invalid("sound speed must be > 0");
  }
  if (!(c.fluid.viscosity >= 0)) invalid("viscosity must be >= 0");
  if (!(n.cfl > 0 && n.cfl <= 1)) invalid("cfl must lie in (0, 1]");
  if (!(n.delta >= 0) || !(n.alpha >= 0) || !(n.beta >= 0)) {
    invalid("delta, alpha and beta must be >= 0");
  }
  if (!(n.skin >= 0 && n.skin <= 1)) invalid("skin must lie in [0, 1]");
  return c;
}

// The plates with unit normals; throws for a zero or non-finite normal or point.
std::vector<Plate> normalised(std::vector<Plate> plates) {
  for (Plate& p : plates) {
    const double norm = std::hypot(p.normal[0], p.normal[1], p.normal[2]);
    if (!(norm > 0) || !std::isfinite(norm) || !std::isfinite(p.point[0] + p.point[1] + p.point[2]))
      invalid("a plate needs a finite point and a nonzero finite normal");
    for (double& c : p.normal) c /= norm;
  }
  return plates;
}

double squared_speed(double vx, double vy, double vz) { return vx * vx + vy * vy + vz * vz; }

// The largest search radius: the support 2h plus the drift allowed between sorts (section 3).
double search_reach(const Config& c) {
  return 2.0 * c.numerics.h_over_dx * c.spacing * (1.0 + 0.5 * c.numerics.skin);
}

}  // namespace

GridGeometry neighbour_grid(const Config& c, const MarkerSet& markers) {
  const double support = 2.0 * c.numerics.h_over_dx * c.spacing;
  std::array<double, 3> lower = c.domain.lower, upper = c.domain.upper;
  const std::vector<double>* coordinate[3] = {&markers.x, &markers.y, &markers.z};
  for (int a = 0; a < 3; ++a) {
    if (c.periodic[a]) continue;
    if (!c.plates.empty()) {
      // Room behind the plates for a particle pushed back by the backstop (removed at h).
      lower[a] -= support;
      upper[a] += support;
    }
    for (double v : *coordinate[a]) {
      lower[a] = std::min(lower[a], v);
      upper[a] = std::max(upper[a], v);
    }
    upper[a] = std::nextafter(upper[a], std::numeric_limits<double>::infinity());
  }
  // Cells of half the support; searches reach the support plus the drift allowed between sorts.
  return GridGeometry::make(lower, upper, c.periodic, 0.5 * support, search_reach(c));
}

ParticleSolver::ParticleSolver(const Config& config, ParticleSet fluid, MarkerSet markers,
                               Boulders boulders)
    : config_(validated(config)),
      h_(config.numerics.h_over_dx * config.spacing),
      plates_(normalised(config.plates)),
      eos_(config.fluid.reference_density, config.fluid.sound_speed, config.fluid.gamma,
           config.fluid.background_pressure),
      grid_(neighbour_grid(config, markers)),
      fluid_(std::move(fluid)),
      markers_(std::move(markers)) {
  FluidForceParameters& p = force_parameters_;
  p.kernel = config_.numerics.kernel;
  p.h = h_;
  p.sound_speed = config_.fluid.sound_speed;
  const DensityDiffusion diffusion = config_.numerics.density_diffusion;
  p.delta = diffusion == DensityDiffusion::none ? 0.0 : config_.numerics.delta;
  p.hydrostatic_density = diffusion == DensityDiffusion::fourtakas
                              ? config_.fluid.reference_density /
                                    (config_.fluid.sound_speed * config_.fluid.sound_speed)
                              : 0.0;
  p.alpha = config_.numerics.alpha;
  p.beta = config_.numerics.beta;
  p.viscosity =
      config_.numerics.laminar == LaminarViscosity::morris ? config_.fluid.viscosity : 0.0;
  p.no_slip_walls = config_.numerics.no_slip_walls;
  p.gravity = config_.gravity;
  for (std::size_t i = 0; i < fluid_.size(); ++i) {
    if (!(fluid_.density[i] > 0) || !(fluid_.mass[i] > 0)) {
      invalid("every particle needs a positive density and mass");
    }
  }
  markers_.wall.resize(markers_.size(), 0);
  for (std::uint16_t w : markers_.wall) wall_count_ = std::max(wall_count_, w + 1);
  for (const Plate& plate : plates_) wall_count_ = std::max(wall_count_, plate.wall + 1);
  if (!plates_.empty())
    plate_integrals_ = PlateIntegrals(config_.numerics.kernel, h_, config_.spacing);
  // The backstop's stiffness from the acoustic limit at c_0 (not the step taken, which may be
  // a short last step before an output time).
  backstop_dt_ = config_.numerics.cfl * h_ / config_.fluid.sound_speed;
  // Markers never move: sort them once.
  std::vector<std::uint32_t> cells;
  const auto order = sort_by_cell(grid_, markers_.x, markers_.y, markers_.z, cells, marker_cells_);
  markers_.permute(order);
  markers_.cell.swap(cells);
  markers_.shrink_to_fit();
  wall_groups_ = cell_groups(grid_, markers_.cell);
  // The groups of fluid cells that may meet a wall marker; the others skip the walls' cells.
  near_walls_ = groups_near_markers(grid_, marker_cells_, search_reach(config_));
  if (boulders.spheres.size() > 0) add_boulders(std::move(boulders));
  wrap_periodic();
  remove_escaped();
  fluid_.shrink_to_fit();
  sort_particles();
  evaluate_forces();
}

ParticleSolver::~ParticleSolver() = default;

void ParticleSolver::add_boulders(Boulders boulders) {
  tracked_boulders_ = boulders.tracked;
  tracked_boulders_.resize(boulders.spheres.size(), 0);
  wall_owner_ = boulders.wall_owner;
  const std::size_t dem_walls = boulders.walls.planes.size() + boulders.walls.triangles.size() +
                                boulders.walls.segments.size();
  for (std::size_t k = wall_owner_.size(); k < dem_walls; ++k)
    wall_owner_.push_back(static_cast<std::uint16_t>(k));
  for (std::uint16_t w : wall_owner_) wall_count_ = std::max(wall_count_, w + 1);
  dem::DemConfig d = boulders.contacts;
  d.record_wall_impulse = config_.record_wall_impulse;
  d.gravity = config_.gravity;
  d.periodic = config_.periodic;
  d.box_lower = config_.domain.lower;
  d.box_upper = config_.domain.upper;
  const dem::SphereSet& s = boulders.spheres;
  const double dx = config_.spacing;
  // Markers down to >= 2h below the surface (section 10.2): ceil(2h/dx) layers.
  const int layers = static_cast<int>(std::ceil(2.0 * h_ / dx - 1e-9));
  for (std::size_t b = 0; b < s.size(); ++b) {
    // Resolved coupling needs a body of at least 2h (section 10.1).
    if (!(2 * s.radius[b] >= 2 * h_)) {
      invalid("boulder " + std::to_string(b) + ": diameter " + std::to_string(2 * s.radius[b]) +
              " m is below 2h = " + std::to_string(2 * h_) +
              " m, too small to resolve (refine spacing)");
    }
    boulder_markers_.add_body(static_cast<std::uint32_t>(b),
                              coupling::sphere_marker_offsets(s.position[b], s.radius[b], dx,
                                                              layers, boulders.lattice_point),
                              dx * dx * dx);
  }
  dem_ =
      std::make_unique<dem::DemSystem>(d, std::move(boulders.spheres), std::move(boulders.walls));
  // The boulders displace the fluid: particles inside a sphere, or inside its image across a
  // periodic face, are dropped. Each sphere searches the fluid's cells within its radius, so
  // thousands of boulders cost no more than a sort of the fluid.
  wrap_periodic();
  sort_particles();
  const dem::SphereSet& placed = dem_->spheres();
  std::size_t displaced = 0;
  for (std::size_t b = 0; b < placed.size(); ++b) {
    // The centre is wrapped into the box by the DEM; the fluid is freshly sorted (no drift).
    coupling::for_each_particle_inside(fluid_, grid_, fluid_cells_, 0.0, placed.position[b],
                                       placed.radius[b],
                                       [&](std::uint32_t i, double, double, double, double) {
                                         if (fluid_.flags[i] & flag_remove) return;
                                         fluid_.flags[i] |= flag_remove;
                                         ++displaced;
                                       });
  }
  if (displaced > 0) {
    fluid_.remove_flagged();
    drift_ = std::numeric_limits<double>::infinity();  // the cell ranges are stale: sort
  }
  // The backstop's spring from the lightest particle and the acoustic step (section 10.1.4).
  if (fluid_.size() > 0) {
    const double m_min = *std::min_element(fluid_.mass.begin(), fluid_.mass.end());
    boulder_backstop_stiffness_ = 0.1 * m_min / (backstop_dt_ * backstop_dt_);
  }
  boulder_acceleration_.assign(dem_->spheres().size(), dem::Vec3{});
  boulder_angular_acceleration_.assign(dem_->spheres().size(), dem::Vec3{});
  place_boulder_markers(0.0);
}

void ParticleSolver::place_boulder_markers(double ahead) {
  const dem::SphereSet& s = dem_->spheres();
  std::vector<coupling::BodyPose> poses(s.size());
  for (std::size_t b = 0; b < s.size(); ++b) {
    // X + ahead V, q rotated by ahead w (the predictor's drift, section 11)
    poses[b] = {s.position[b] + ahead * s.velocity[b],
                s.velocity[b],
                s.angular_velocity[b],
                boulder_acceleration_[b],
                boulder_angular_acceleration_[b],
                dem::rotate(s.orientation[b], s.angular_velocity[b], ahead)};
  }
  boulder_markers_.place(grid_, poses, 2.0 * h_);
}

bool ParticleSolver::boulder_escaped(std::size_t b) const {
  const dem::SphereSet& s = dem_->spheres();
  for (int a = 0; a < 3; ++a) {
    if (grid_.periodic[a]) continue;
    if (s.position[b][a] + s.radius[b] < grid_.lower[a] ||
        s.position[b][a] - s.radius[b] > grid_.upper[a])
      return true;
  }
  return false;
}

void ParticleSolver::hold_escaped_boulders() {
  for (std::size_t b = 0; b < dem_->spheres().size(); ++b) {
    if (!dem_->spheres().fixed[b] && boulder_escaped(b)) {
      dem_->hold(b);
      boulder_acceleration_[b] = boulder_angular_acceleration_[b] = dem::Vec3{};
    }
  }
}

void ParticleSolver::advance_boulders(double dt) {
  // The SPH loads of the half step, held over the DEM sub-steps (sections 9.4, 10.4).
  dem_->set_external_loads(boulder_force_, boulder_torque_);
  const std::vector<dem::Vec3> v0 = dem_->spheres().velocity;
  const std::vector<dem::Vec3> w0 = dem_->spheres().angular_velocity;
  // N_sub = ceil(dt_SPH / dt_DEM) (section 9.4)
  const long n_sub = std::max(1L, static_cast<long>(std::ceil(dt / dem_->stable_time_step())));
  for (long k = 0; k < n_sub; ++k) dem_->advance(dt / static_cast<double>(n_sub));
  dem_steps_ += n_sub;
  const dem::SphereSet& s = dem_->spheres();
  for (std::size_t b = 0; b < s.size(); ++b) {
    boulder_acceleration_[b] = (1.0 / dt) * (s.velocity[b] - v0[b]);
    boulder_angular_acceleration_[b] = (1.0 / dt) * (s.angular_velocity[b] - w0[b]);
  }
}

std::string ParticleSolver::summary() const {
  std::string s = "particles/sph " + std::to_string(fluid_.size()) + " fluid particles, " +
                  std::to_string(markers_.size()) + " wall markers, ";
  if (dem_) {
    s += std::to_string(dem_->spheres().size()) + " boulders (" +
         std::to_string(boulder_markers_.size()) + " markers), ";
  }
  return s + "dx = " + std::to_string(config_.spacing) + " m";
}

void ParticleSolver::sort_particles() {
  std::vector<std::uint32_t> cells;
  const auto order = sort_by_cell(grid_, fluid_.x, fluid_.y, fluid_.z, cells, fluid_cells_);
  fluid_.permute(order);
  fluid_.cell.swap(cells);
  drift_ = 0;
  ++sorts_;
}

void ParticleSolver::wrap_periodic() {
  const long n = static_cast<long>(fluid_.size());
  std::vector<double>* coordinate[3] = {&fluid_.x, &fluid_.y, &fluid_.z};
  bool wrapped = false;
  for (int a = 0; a < 3; ++a) {
    if (!config_.periodic[a]) continue;
    double* v = coordinate[a]->data();
#pragma omp parallel for schedule(static) reduction(|| : wrapped)
    for (long i = 0; i < n; ++i) {
      const double w = grid_.wrap(a, v[i]);
      wrapped = wrapped || w != v[i];
      v[i] = w;
    }
  }
  // A wrapped particle is no longer in the cell it was sorted into: sort again.
  if (wrapped) drift_ = std::numeric_limits<double>::infinity();
}

void ParticleSolver::remove_escaped() {
  // The grid spans the domain and every marker along closed axes: a particle beyond it has
  // left through an open side or passed through all of a wall's marker layers. One that has
  // only crossed a wall's surface is still among the markers, which push it back.
  bool any = false;
  for (std::size_t i = 0; i < fluid_.size(); ++i) {
    const double p[3] = {fluid_.x[i], fluid_.y[i], fluid_.z[i]};
    // A particle that went NaN has not escaped: the step fails, naming it (section 8).
    if (!std::isfinite(p[0] + p[1] + p[2]))
      throw std::runtime_error("SPH: the state became non-finite at t = " + std::to_string(time_) +
                               " s: " + state_problem());
    bool outside = false;
    for (int a = 0; a < 3; ++a) {
      if (!config_.periodic[a] && !(p[a] >= grid_.lower[a] && p[a] <= grid_.upper[a])) {
        outside = true;
      }
    }
    // Through a plate: more than h behind it.
    for (const Plate& plate : plates_)
      outside = outside || plate_distance(plate, p[0], p[1], p[2]) < -h_;
    if (outside) {
      fluid_.flags[i] |= flag_remove;
      removed_mass_ += fluid_.mass[i];
      ++removed_count_;
      any = true;
    }
  }
  if (any) {
    fluid_.remove_flagged();
    drift_ = std::numeric_limits<double>::infinity();  // the cell ranges are stale: sort
  }
}

void ParticleSolver::update_pressure() {
  const long n = static_cast<long>(fluid_.size());
#pragma omp parallel for schedule(static)
  for (long i = 0; i < n; ++i) {
    fluid_.pressure[i] = eos_.pressure(fluid_.density[i]);
    fluid_.sound_speed[i] = eos_.sound_speed(fluid_.density[i]);
  }
}

void ParticleSolver::evaluate_forces(bool boulder_loads) {
  // Sort again once a particle may have drifted half the skin (section 3); until then the
  // searches widen by the drift.
  const double support = 2.0 * h_;
  if (drift_ > 0.5 * config_.numerics.skin * support) sort_particles();
  force_parameters_.fluid_reach = support + drift_;
  force_parameters_.fluid_bounds = bounds_of(fluid_);
  update_pressure();
  if (markers_.size() > 0) {
    extrapolate_to_markers(grid_, fluid_, fluid_cells_, force_parameters_.fluid_bounds, markers_,
                           wall_groups_, config_.numerics.kernel, h_, support + drift_, eos_,
                           config_.gravity);
  }
  sph::MarkerSet& bodies = boulder_markers_.markers();
  boulder_loads_current_ = false;
  if (bodies.size() > 0) {
    extrapolate_to_markers(grid_, fluid_, fluid_cells_, force_parameters_.fluid_bounds, bodies,
                           boulder_markers_.grids().groups, config_.numerics.kernel, h_,
                           support + drift_, eos_, config_.gravity,
                           boulder_markers_.acceleration());
  }
  const MarkerCells walls{&markers_, &marker_cells_, near_walls_.data()};
  const BodyMarkers body_markers =
      boulder_markers_.for_fluid_loop(dem_ ? dem_->spheres().size() : 0);
  // The boulders' loads, when asked: the reactions of their markers' pairs (section 10.1).
  BodyLoads loads;
  const bool reduce_loads = bodies.size() > 0 && boulder_loads;
  const auto start = std::chrono::steady_clock::now();
  const PairCount counted = fluid_forces(grid_, fluid_, fluid_cells_, walls, body_markers,
                                         force_parameters_, reduce_loads ? &loads : nullptr);
  if (reduce_loads) {
    boulder_force_ = std::move(loads.force);
    boulder_torque_ = std::move(loads.torque);
    boulder_loads_current_ = true;
  }
  pairs_ = counted.pairs;
  fewest_neighbours_ = counted.fewest;
  if (!plates_.empty()) {
    add_plate_forces(fluid_, plates_, plate_integrals_, force_parameters_, eos_, config_.spacing,
                     backstop_dt_, plate_loads_);
  }
  if (dem_) {
    coupling::add_backstop(fluid_, grid_, fluid_cells_, drift_, boulder_markers_.centres(),
                           dem_->spheres().radius, boulder_backstop_stiffness_, boulder_backstop_);
    if (boulder_loads_current_) {
      // The half step's loads: the backstop's part of them, then their sum (section 10.1.4).
      double markers = 0;
      for (const dem::Vec3& f : boulder_force_) markers += dem::norm(f);
      const double all = markers + boulder_backstop_.magnitude;
      boulder_backstop_share_ = all > 0 ? boulder_backstop_.magnitude / all : 0.0;
      add_backstop_loads();
    }
  }
  force_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void ParticleSolver::update_boulder_loads() const {
  if (!dem_ || boulder_loads_current_) return;
  // The SPH loads on the boulders: the reactions of their marker pairs (section 10.1).
  const sph::MarkerSet& bodies = boulder_markers_.markers();
  std::vector<double> fx, fy, fz;
  marker_reactions(grid_, fluid_, fluid_cells_, bodies, boulder_markers_.grids().groups,
                   force_parameters_, fx, fy, fz);
  boulder_markers_.body_loads(fx, fy, fz, dem_->spheres().size(), boulder_force_, boulder_torque_);
  add_backstop_loads();
  boulder_loads_current_ = true;
}

void ParticleSolver::add_backstop_loads() const {
  for (std::size_t b = 0; b < boulder_force_.size(); ++b)
    boulder_force_[b] += boulder_backstop_.force[b];  // central: no torque (section 10.1.4)
}

const std::vector<dem::Vec3>& ParticleSolver::boulder_sph_force() const {
  update_boulder_loads();
  return boulder_force_;
}

const std::vector<dem::Vec3>& ParticleSolver::boulder_sph_torque() const {
  update_boulder_loads();
  return boulder_torque_;
}

double ParticleSolver::max_speed() const {
  const long n = static_cast<long>(fluid_.size());
  double v2 = 0;
#pragma omp parallel for schedule(static) reduction(max : v2)
  for (long i = 0; i < n; ++i)
    v2 = std::max(v2, squared_speed(fluid_.vx[i], fluid_.vy[i], fluid_.vz[i]));
  return std::sqrt(v2);
}

ParticleSolver::TimeStepLimits ParticleSolver::time_step_limits() const {
  // dt = min(cfl h/(c_max + U_max), 0.125 h^2 rho_min/mu, 0.25 sqrt(h/|a|_max)), growing by at
  // most 1.1 per step (section 11).
  const long n = static_cast<long>(fluid_.size());
  double c_max = config_.fluid.sound_speed, v2 = 0, a2 = 0;
  double rho_min = config_.fluid.reference_density;
#pragma omp parallel for schedule(static) reduction(max : c_max, v2, a2) reduction(min : rho_min)
  for (long i = 0; i < n; ++i) {
    c_max = std::max(c_max, fluid_.sound_speed[i]);
    rho_min = std::min(rho_min, fluid_.density[i]);
    v2 = std::max(v2, squared_speed(fluid_.vx[i], fluid_.vy[i], fluid_.vz[i]));
    a2 = std::max(a2, squared_speed(fluid_.ax[i], fluid_.ay[i], fluid_.az[i]));
  }
  // Marker speeds enter U_max, so that markers move < 0.33 dx per step (section 11).
  v2 = std::max(v2, boulder_markers_.max_speed() * boulder_markers_.max_speed());
  const Numerics& num = config_.numerics;
  const double none = std::numeric_limits<double>::infinity();
  const double nu = force_parameters_.viscosity / rho_min;
  return {num.cfl * h_ / (c_max + std::sqrt(v2)), nu > 0 ? num.viscous_number * h_ * h_ / nu : none,
          a2 > 0 ? num.force_number * std::sqrt(h_ / std::sqrt(a2)) : none,
          last_dt_ > 0 ? 1.1 * last_dt_ : none};
}

double ParticleSolver::stable_time_step() const {
  const TimeStepLimits l = time_step_limits();
  return std::min({l.acoustic, l.viscous, l.force, l.growth});
}

void ParticleSolver::advance(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) invalid("time step must be finite and > 0");
  ParticleSet& f = fluid_;
  const long n = static_cast<long>(f.size());
  const double half = 0.5 * dt;
  // Predictor (section 11): x^{n+1/2} = x^n + dt/2 v^n, v^{n+1/2} = v^n + dt/2 a^n,
  // rho^{n+1/2} = rho^n + dt/2 D rho^n.
  const double speed_n = max_speed();
#pragma omp parallel for schedule(static)
  for (long i = 0; i < n; ++i) {
    f.vx_n[i] = f.vx[i];
    f.vy_n[i] = f.vy[i];
    f.vz_n[i] = f.vz[i];
    f.density_n[i] = f.density[i];
    f.x[i] += half * f.vx[i];
    f.y[i] += half * f.vy[i];
    f.z[i] += half * f.vz[i];
    f.vx[i] += half * f.ax[i];
    f.vy[i] += half * f.ay[i];
    f.vz[i] += half * f.az[i];
    f.density[i] += half * f.density_rate[i];
  }
  wrap_periodic();
  drift_ += half * speed_n;
  if (dem_) place_boulder_markers(half);  // X^{n+1/2} = X^n + dt/2 V^n (section 11)
  evaluate_forces(dem_ != nullptr);       // the boulders' loads for the DEM sub-steps
  if (dem_) {
    step_sph_force_ = total(boulder_sph_force());  // the half step's, which the DEM holds
  }
  if (config_.record_wall_impulse && markers_.size() > 0) {
    // The corrector moves the fluid with these loads: the walls' share, -dt sum_k f_k.
    std::vector<double> fx, fy, fz;
    marker_reactions(grid_, fluid_, fluid_cells_, markers_, wall_groups_, force_parameters_, fx, fy,
                     fz);
    for (std::size_t k = 0; k < fx.size(); ++k)
      fluid_wall_impulse_ -= dt * dem::Vec3{fx[k], fy[k], fz[k]};
  }
  if (config_.record_wall_impulse) {
    for (const auto& force : plate_loads_.force) fluid_wall_impulse_ -= dt * dem::Vec3(force);
  }
  // Corrector: v^{n+1} = v^n + dt a^{n+1/2}; x^{n+1} = x^{n+1/2} + dt/2 v^{n+1};
  // rho^{n+1} = rho^n (2 - eps)/(2 + eps), eps = -(D rho^{n+1/2}/rho^{n+1/2}) dt.
#pragma omp parallel for schedule(static)
  for (long i = 0; i < n; ++i) {
    f.vx[i] = f.vx_n[i] + dt * f.ax[i];
    f.vy[i] = f.vy_n[i] + dt * f.ay[i];
    f.vz[i] = f.vz_n[i] + dt * f.az[i];
    f.x[i] += half * f.vx[i];
    f.y[i] += half * f.vy[i];
    f.z[i] += half * f.vz[i];
    const double eps = -(f.density_rate[i] / f.density[i]) * dt;
    f.density[i] = f.density_n[i] * (2.0 - eps) / (2.0 + eps);
  }
  wrap_periodic();
  remove_escaped();
  drift_ += half * max_speed();
  if (dem_) {
    advance_boulders(dt);  // the DEM sub-cycle over [t^n, t^{n+1}] from the state at n
    hold_escaped_boulders();
    place_boulder_markers(0.0);
  }
  evaluate_forces();
  last_dt_ = dt;
  time_ += dt;
  ++steps_;
}

void ParticleSolver::save_state(io::CheckpointWriter& out) const {
  fluid_.save(out, "fluid/");
  out.put("fluid/cell_start", fluid_cells_.start);
  out.put("sph/time", time_);
  out.put("sph/last_dt", last_dt_);
  out.put("sph/drift", drift_);
  out.put("sph/steps", steps_);
  out.put("sph/sorts", sorts_);
  out.put("sph/removed_count", removed_count_);
  out.put("sph/removed_mass", removed_mass_);
  out.put("sph/fluid_wall_impulse", fluid_wall_impulse_);
  out.put("sph/boulders", static_cast<long>(dem_ ? dem_->spheres().size() : 0));
  if (!dem_) return;
  dem_->save_state(out);
  out.put("sph/dem_steps", dem_steps_);
  out.put("sph/boulder_acceleration", boulder_acceleration_);
  out.put("sph/boulder_angular_acceleration", boulder_angular_acceleration_);
  // The last half step's diagnostics, which a resumed run reports until its first step.
  out.put("sph/boulder_backstop_share", boulder_backstop_share_);
  if (step_sph_force_) out.put("sph/step_sph_force", *step_sph_force_);
}

void ParticleSolver::load_state(const io::CheckpointReader& in) {
  const long boulders = dem_ ? static_cast<long>(dem_->spheres().size()) : 0;
  if (in.value<long>("sph/boulders") != boulders)
    throw std::runtime_error("checkpoint: " + std::to_string(in.value<long>("sph/boulders")) +
                             " boulders, this scenario has " + std::to_string(boulders));
  fluid_.load(in, "fluid/");
  in.get("fluid/cell_start", fluid_cells_.start);
  if (fluid_cells_.start.size() != static_cast<std::size_t>(grid_.cell_count()) + 1)
    throw std::runtime_error("checkpoint: the neighbour grid differs from this scenario's");
  in.get("sph/time", time_);
  in.get("sph/last_dt", last_dt_);
  in.get("sph/drift", drift_);
  in.get("sph/steps", steps_);
  in.get("sph/sorts", sorts_);
  in.get("sph/removed_count", removed_count_);
  in.get("sph/removed_mass", removed_mass_);
  in.get("sph/fluid_wall_impulse", fluid_wall_impulse_);
  if (dem_) {
    dem_->load_state(in);
    in.get("sph/dem_steps", dem_steps_);
    in.get("sph/boulder_acceleration", boulder_acceleration_);
    in.get("sph/boulder_angular_acceleration", boulder_angular_acceleration_);
    place_boulder_markers(0.0);
  }
  // The end of advance(): the forces of this state (drift_ is below the sort threshold there).
  evaluate_forces();
  step_sph_force_.reset();
  if (dem_) {  // (absent from the checkpoints of earlier versions: reported from the next step)
    boulder_backstop_share_ = 0;
    if (in.has("sph/boulder_backstop_share"))
      in.get("sph/boulder_backstop_share", boulder_backstop_share_);
    if (in.has("sph/step_sph_force")) {
      dem::Vec3 force;
      in.get("sph/step_sph_force", force);
      step_sph_force_ = force;
    }
  }
}

void ParticleSolver::set_velocity(const std::vector<double>& vx, const std::vector<double>& vy,
                                  const std::vector<double>& vz) {
  if (vx.size() != fluid_.size() || vy.size() != fluid_.size() || vz.size() != fluid_.size()) {
    invalid("set_velocity: size mismatch");
  }
  fluid_.vx = vx;
  fluid_.vy = vy;
  fluid_.vz = vz;
  evaluate_forces();
}

runtime::Diagnostics ParticleSolver::diagnostics() const {
  const ParticleSet& f = fluid_;
  const double rho0 = eos_.reference_density();
  double mass = 0, kinetic = 0, potential = 0, v2 = 0, px = 0, py = 0, pz = 0;
  double rho_min = f.size() ? std::numeric_limits<double>::infinity() : rho0;
  double rho_max = f.size() ? 0.0 : rho0;
  const auto& g = config_.gravity;
  for (std::size_t i = 0; i < f.size(); ++i) {  // serial, fixed order
    const double s2 = squared_speed(f.vx[i], f.vy[i], f.vz[i]);
    mass += f.mass[i];
    px += f.mass[i] * f.vx[i];
    py += f.mass[i] * f.vy[i];
    pz += f.mass[i] * f.vz[i];
    kinetic += 0.5 * f.mass[i] * s2;
    potential -= f.mass[i] * (g[0] * f.x[i] + g[1] * f.y[i] + g[2] * f.z[i]);  // -m g . x
    v2 = std::max(v2, s2);
    rho_min = std::min(rho_min, f.density[i]);
    rho_max = std::max(rho_max, f.density[i]);
  }
  const TimeStepLimits limits = time_step_limits();
  runtime::Diagnostics d = {
      {"mass", mass},
      {"fluid_particles", static_cast<double>(f.size())},
      {"wall_markers", static_cast<double>(markers_.size())},
      {"removed_particles", static_cast<double>(removed_count_)},
      {"removed_mass", removed_mass_},
      {"momentum_x", px},
      {"momentum_y", py},
      {"momentum_z", pz},
      {"kinetic_energy", kinetic},
      {"potential_energy", potential},
      {"max_speed", std::sqrt(v2)},
      // max |v| / c_0: above 0.1 the weak compressibility no longer holds (section 8).
      {"max_mach", std::sqrt(v2) / eos_.reference_sound_speed()},
      {"min_density_ratio", rho_min / rho0},
      {"max_density_ratio", rho_max / rho0},
      {"dt", last_dt_},
      // The next step's limits (section 11): the smallest binds; inf where none applies.
      {"dt_acoustic", limits.acoustic},
      {"dt_viscous", limits.viscous},
      {"dt_force", limits.force},
      {"neighbours_per_particle", f.size() ? static_cast<double>(pairs_) / f.size() : 0.0},
      // The fewest neighbours (fluid and markers) of any particle (section 3).
      {"min_neighbours_per_particle", static_cast<double>(fewest_neighbours_)},
      // Pairs with r < 2h per second of the last interaction loop (section 13).
      {"pair_interactions_per_second",
       force_seconds_ > 0 ? static_cast<double>(pairs_) / force_seconds_ : 0.0}};
  if (!plates_.empty()) {
    // The part of the plates' loads the penalty backstop carried (section 10.1.4).
    d.push_back({"plate_backstop_share",
                 plate_loads_.total > 0 ? plate_loads_.backstop / plate_loads_.total : 0.0});
  }
  if (dem_) {
    const dem::SphereSet& s = dem_->spheres();
    dem::Vec3 momentum{};
    for (std::size_t b = 0; b < s.size(); ++b) momentum += s.mass[b] * s.velocity[b];
    // The last step's SPH force, as the DEM held it; before a first step, this state's. So the
    // progress reports of every step cost no reaction pass.
    const dem::Vec3 sph_force = step_sph_force_ ? *step_sph_force_ : total(boulder_sph_force());
    std::size_t escaped = 0;
    for (std::size_t b = 0; b < s.size(); ++b) escaped += boulder_escaped(b) ? 1 : 0;
    const std::pair<std::string, double> boulders[] = {
        {"boulders", static_cast<double>(s.size())},
        {"boulder_markers", static_cast<double>(boulder_markers_.size())},
        {"boulder_kinetic_energy", dem_->kinetic_energy()},
        {"boulder_potential_energy", dem_->potential_energy()},
        {"boulder_momentum_x", momentum[0]},
        {"boulder_momentum_y", momentum[1]},
        {"boulder_momentum_z", momentum[2]},
        // The SPH force on all boulders (section 10.1) over the last step, the DEM contacts and
        // sub-steps.
        {"boulder_sph_force_x", sph_force[0]},
        {"boulder_sph_force_y", sph_force[1]},
        {"boulder_sph_force_z", sph_force[2]},
        // The part of them the penalty backstop carried (section 10.1.4).
        {"boulder_backstop_share", boulder_backstop_share_},
        // Boulders held where they left the grid along a closed axis.
        {"escaped_boulders", static_cast<double>(escaped)},
        {"boulder_contacts", static_cast<double>(dem_->contact_count())},
        {"dem_steps", static_cast<double>(dem_steps_)}};
    d.insert(d.end(), std::begin(boulders), std::end(boulders));
  }
  return d;
}

std::string ParticleSolver::state_warning() const {
  // Above max |v|/c_0 = 0.1 the density varies by more than about 1 %: the weakly
  // compressible model no longer holds (section 4.2, 8).
  const double mach = max_speed() / eos_.reference_sound_speed();
  if (!(mach > 0.1)) return {};
  char text[160];
  std::snprintf(text, sizeof text,
                "max |v|/c_0 = %.3f exceeds 0.1: density errors above 1%%; raise the sound speed "
                "(particles.fluid.sound_speed or mach_number)",
                mach);
  return text;
}

io::Mesh ParticleSolver::mesh() const {
  io::Mesh m;
  m.topology = io::Topology::polyvertex;
  m.centring = io::Centring::node;
  const std::size_t n = fluid_.size();
  m.field_shape = {static_cast<long>(n)};
  m.nodes.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    m.nodes[3 * i] = fluid_.x[i];
    m.nodes[3 * i + 1] = fluid_.y[i];
    m.nodes[3 * i + 2] = fluid_.z[i];
  }
  return m;
}

std::vector<runtime::Field> ParticleSolver::fields() const {
  const ParticleSet& f = fluid_;
  const std::size_t n = f.size();
  std::vector<double> velocity(3 * n), phase(n), id(n);
  for (std::size_t i = 0; i < n; ++i) {
    velocity[3 * i] = f.vx[i];
    velocity[3 * i + 1] = f.vy[i];
    velocity[3 * i + 2] = f.vz[i];
    phase[i] = static_cast<double>(f.phase[i]);
    id[i] = static_cast<double>(f.id[i]);
  }
  std::vector<runtime::Field> out;
  out.push_back({"velocity", "m/s", std::move(velocity), 3});
  out.push_back({"density", "kg/m^3", f.density});
  out.push_back({"pressure", "Pa", f.pressure});
  out.push_back({"phase", "1", std::move(phase)});
  out.push_back({"id", "1", std::move(id)});
  return out;
}

dem::Vec3 ParticleSolver::wall_impulse() const {
  return dem_ ? fluid_wall_impulse_ + dem_->wall_impulse() : fluid_wall_impulse_;
}

std::vector<io::Gauge> ParticleSolver::gauges() const {
  std::vector<io::Gauge> g;
  const auto add3 = [&](const std::string& name, const char* units, const dem::Vec3& v) {
    g.push_back({name + "_x", units, v[0]});
    g.push_back({name + "_y", units, v[1]});
    g.push_back({name + "_z", units, v[2]});
  };
  std::vector<dem::Vec3> wall_force(static_cast<std::size_t>(wall_count_), dem::Vec3{});
  if (dem_) {
    const dem::SphereSet& s = dem_->spheres();
    const std::vector<dem::Vec3> contact = dem_->contact_forces();
    update_boulder_loads();
    for (std::size_t b = 0; b < s.size(); ++b) {
      const std::string name = "boulder_" + std::to_string(b);
      if (tracked_boulders_[b]) {
        g.push_back({name + "_x", "m", s.position[b][0]});
        g.push_back({name + "_y", "m", s.position[b][1]});
        g.push_back({name + "_z", "m", s.position[b][2]});
        g.push_back({name + "_vx", "m/s", s.velocity[b][0]});
        g.push_back({name + "_vy", "m/s", s.velocity[b][1]});
        g.push_back({name + "_vz", "m/s", s.velocity[b][2]});
      }
      add3(name + "_sph_force", "N", boulder_force_[b]);
      add3(name + "_sph_torque", "N m", boulder_torque_[b]);
      add3(name + "_contact_force", "N", contact[b]);
    }
    g.push_back({"boulders_kinetic_energy", "J", dem_->kinetic_energy()});
    g.push_back({"boulders_potential_energy", "J", dem_->potential_energy()});
    const std::vector<dem::Vec3> planes = dem_->wall_forces();
    for (std::size_t k = 0; k < planes.size(); ++k) wall_force[wall_owner_[k]] += planes[k];
  }
  if (markers_.size() > 0 && wall_count_ > 0) {
    // The fluid's force on each wall: the reactions on its markers (section 5).
    std::vector<double> fx, fy, fz;
    marker_reactions(grid_, fluid_, fluid_cells_, markers_, wall_groups_, force_parameters_, fx, fy,
                     fz);
    for (std::size_t k = 0; k < markers_.size(); ++k)
      wall_force[markers_.wall[k]] += dem::Vec3{fx[k], fy[k], fz[k]};
  }
  for (std::size_t k = 0; k < plates_.size(); ++k)
    wall_force[plates_[k].wall] += dem::Vec3(plate_loads_.force[k]);
  for (int w = 0; w < wall_count_; ++w)
    add3("wall_" + std::to_string(w) + "_force", "N", wall_force[w]);
  if (!config_.tracked_particles.empty()) {
    std::vector<dem::Vec3> at(config_.tracked_particles.size(),
                              dem::Vec3{std::nan(""), std::nan(""), std::nan("")});
    for (std::size_t i = 0; i < fluid_.size(); ++i) {
      for (std::size_t t = 0; t < at.size(); ++t) {
        if (fluid_.id[i] == config_.tracked_particles[t])
          at[t] = {fluid_.x[i], fluid_.y[i], fluid_.z[i]};
      }
    }
    for (std::size_t t = 0; t < at.size(); ++t)
      add3("particle_" + std::to_string(config_.tracked_particles[t]), "m", at[t]);
  }
  return g;
}

io::BodySet ParticleSolver::bodies() const {
  io::BodySet b;
  if (!dem_) return b;
  const dem::SphereSet& s = dem_->spheres();
  const std::size_t n = s.size();
  update_boulder_loads();
  std::vector<double> velocity(3 * n), spin(3 * n), orientation(4 * n), force(3 * n), torque(3 * n);
  b.centres.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      b.centres[3 * i + a] = s.position[i][a];
      velocity[3 * i + a] = s.velocity[i][a];
      spin[3 * i + a] = s.angular_velocity[i][a];
      force[3 * i + a] = boulder_force_[i][a];
      torque[3 * i + a] = boulder_torque_[i][a];
    }
    for (int a = 0; a < 4; ++a) orientation[4 * i + a] = s.orientation[i][a];
  }
  b.fields.push_back({"radius", "m", s.radius});
  b.fields.push_back({"velocity", "m/s", std::move(velocity), 3});
  b.fields.push_back({"angular_velocity", "rad/s", std::move(spin), 3});
  b.fields.push_back({"orientation", "1", std::move(orientation), 4});
  b.fields.push_back({"sph_force", "N", std::move(force), 3});
  b.fields.push_back({"sph_torque", "N m", std::move(torque), 3});
  return b;
}

namespace {

// Whether particle i's state is usable: finite position, velocity and density, density > 0.
bool particle_ok(const ParticleSet& f, std::size_t i) {
  return std::isfinite(f.x[i] + f.y[i] + f.z[i] + f.vx[i] + f.vy[i] + f.vz[i]) &&
         std::isfinite(f.density[i]) && f.density[i] > 0;
}

// Whether boulder b's position and velocities are finite.
bool boulder_ok(const dem::SphereSet& s, std::size_t b) {
  const dem::Vec3 sum = s.position[b] + s.velocity[b] + s.angular_velocity[b];
  return std::isfinite(sum[0] + sum[1] + sum[2]);
}

}  // namespace

bool ParticleSolver::state_is_finite() const {
  for (std::size_t i = 0; i < fluid_.size(); ++i) {
    if (!particle_ok(fluid_, i)) return false;
  }
  if (dem_) {
    for (std::size_t b = 0; b < dem_->spheres().size(); ++b) {
      if (!boulder_ok(dem_->spheres(), b)) return false;
    }
  }
  return true;
}

std::string ParticleSolver::state_problem() const {
  if (dem_) {
    const dem::SphereSet& s = dem_->spheres();
    for (std::size_t b = 0; b < s.size(); ++b) {
      if (boulder_ok(s, b)) continue;
      std::ostringstream o;
      o << "boulder " << b << " at (" << s.position[b][0] << ", " << s.position[b][1] << ", "
        << s.position[b][2] << ") m, velocity (" << s.velocity[b][0] << ", " << s.velocity[b][1]
        << ", " << s.velocity[b][2] << ") m/s";
      return o.str();
    }
  }
  const ParticleSet& f = fluid_;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (particle_ok(f, i)) continue;
    std::ostringstream s;
    s << "particle " << f.id[i] << " at (" << f.x[i] << ", " << f.y[i] << ", " << f.z[i]
      << ") m, velocity (" << f.vx[i] << ", " << f.vy[i] << ", " << f.vz[i] << ") m/s, density "
      << f.density[i] << " kg/m^3";
    return s.str();
  }
  return {};
}

std::size_t ParticleSolver::bytes() const {
  return fluid_.bytes() + markers_.bytes() + boulder_markers_.bytes() +
         (fluid_cells_.start.capacity() + marker_cells_.start.capacity()) * sizeof(std::uint32_t) +
         near_walls_.capacity() + wall_groups_.capacity() * sizeof(long);
}

}  // namespace debris::sph
